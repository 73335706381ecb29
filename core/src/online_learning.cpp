// Online model learning of one streamed axis (see online_learning.hpp).
#include "quell/online_learning.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "quell/error.hpp"

namespace quell {
namespace {

// A delay estimate is kept when prediction and aligned measurement correlate this well.
constexpr double kKeptDelayCorrelation = 0.9;

void validate_settings(const OnlineLearningSettings& s) {
  if (!(std::isfinite(s.sample_time_s) && s.sample_time_s > 0))
    throw InvalidInput("sample_time_s", "must be a finite number > 0 s");
  if (s.window_samples < 1000) throw InvalidInput("window_samples", "must be >= 1000");
  if (s.refit_samples < 100 || s.refit_samples > s.window_samples)
    throw InvalidInput("refit_samples", "must be from 100 to window_samples (" +
                                            std::to_string(s.window_samples) + ")");
  if (s.min_fit_samples < 100 || s.min_fit_samples > s.window_samples)
    throw InvalidInput("min_fit_samples", "must be from 100 to window_samples (" +
                                              std::to_string(s.window_samples) + ")");
  if (s.delay_samples && (*s.delay_samples < 0 || *s.delay_samples >= s.window_samples / 2))
    throw InvalidInput("delay_samples", "must be from 0 to window_samples / 2");
  if (s.max_delay_samples < 0) throw InvalidInput("max_delay_samples", "must be >= 0");
  if (!(s.min_improvement >= 0 && s.min_improvement < 1))
    throw InvalidInput("min_improvement", "must be in [0, 1)");
}

}  // namespace

OnlineModelLearner::OnlineModelLearner(const ModalModel& model,
                                       const OnlineLearningSettings& settings)
    : model_(model), settings_(settings), delay_(settings.delay_samples) {
  validate_settings(settings);
  try {
    validate(PlantModel(model));
  } catch (const InvalidInput& e) {
    throw e.at("model");
  }
}

void OnlineModelLearner::add_command(std::span<const double> command) {
  command_.insert(command_.end(), command.begin(), command.end());
  trim();
}

void OnlineModelLearner::check_measurement(long first_sample,
                                           std::span<const double> measured) const {
  const long count = static_cast<long>(measured.size());
  if (first_sample < measured_end())
    throw InvalidInput("first_sample", "is " + std::to_string(first_sample) + ": samples up to " +
                                           std::to_string(measured_end()) +
                                           " were measured already (measurements come in order)");
  if (first_sample + count > command_end())
    throw InvalidInput("first_sample", "measures samples up to " +
                                           std::to_string(first_sample + count) + " but only " +
                                           std::to_string(command_end()) +
                                           " command samples were sent");
  if (first_sample < command_base_)
    throw InvalidInput("first_sample", "is older than the command kept (from sample " +
                                           std::to_string(command_base_) + ")");
  for (long k = 0; k < count; ++k)
    if (!std::isfinite(measured[static_cast<std::size_t>(k)]))
      throw InvalidInput("measured[" + std::to_string(k) + "]", "must be a finite number");
}

void OnlineModelLearner::add_measurement(long first_sample, std::span<const double> measured) {
  check_measurement(first_sample, measured);
  if (first_sample > measured_end()) {  // a gap: a window must be contiguous
    measured_.clear();
    measured_base_ = first_sample;
    measured_at_last_fit_ = first_sample;
  }
  measured_.insert(measured_.end(), measured.begin(), measured.end());
  trim();
}

void OnlineModelLearner::trim() {
  // Compacted in steps of a refit so that a push costs no copy of the whole buffer.
  const long keep_measured = settings_.window_samples;
  const long excess = static_cast<long>(measured_.size()) - keep_measured;
  if (excess >= settings_.refit_samples) {
    measured_.erase(measured_.begin(), measured_.begin() + excess);
    measured_base_ += excess;
  }
  // The command the next window needs; without measurements the command still stays bounded
  // (a backlog of two windows).
  const long window_start = std::max(measured_base_, measured_end() - keep_measured);
  const long needed_from =
      std::max({0L, window_start, command_end() - 2 * settings_.window_samples});
  const long drop = needed_from - command_base_;
  if (drop >= settings_.refit_samples) {
    command_.erase(command_.begin(), command_.begin() + drop);
    command_base_ += drop;
  }
  // Measurements lagging the command by more than a window lose their command to the backlog
  // bound: they go too, or a fit would pair them with memory before the command kept.
  const long stale = std::min(command_base_ - measured_base_, static_cast<long>(measured_.size()));
  if (stale > 0) {
    measured_.erase(measured_.begin(), measured_.begin() + stale);
    measured_base_ += stale;
  }
}

bool OnlineModelLearner::fit_due() const {
  return !running_ && measured_end() - measured_at_last_fit_ >= settings_.refit_samples &&
         measured_end() - measured_base_ >= settings_.min_fit_samples;
}

FitRequest OnlineModelLearner::next_fit() {
  running_ = true;
  measured_at_last_fit_ = measured_end();
  const long w1 = measured_end();
  const long w0 = std::max(measured_base_, w1 - settings_.window_samples);
  FitRequest r;
  r.start = model_;
  r.command = Eigen::Map<const Eigen::VectorXd>(command_.data() + (w0 - command_base_), w1 - w0);
  r.measured = Eigen::Map<const Eigen::VectorXd>(measured_.data() + (w0 - measured_base_), w1 - w0);
  r.first_sample = w0;
  r.sample_time_s = settings_.sample_time_s;
  r.options.quantity = settings_.quantity;
  r.options.max_iterations = settings_.max_iterations;
  r.options.delay_samples = delay_;
  r.options.max_delay_samples = settings_.max_delay_samples;
  // refine_modal_model takes the axis at rest at the first command sample, which holds only
  // for a window that starts the stream; elsewhere the plant moves there and the modes' free
  // response from that unknown state is fitted too.
  r.options.estimate_initial_state = w0 > 0;
  return r;
}

ModelRefinement OnlineModelLearner::run_fit(const FitRequest& r) {
  return refine_modal_model(r.start, r.command, r.measured, r.sample_time_s, r.options);
}

std::optional<ModalModel> OnlineModelLearner::finish_fit(const ModelRefinement& refinement) {
  running_ = false;
  ++fits_;
  // The first confident estimate is kept: later windows then all use the same alignment.
  if (!delay_ && refinement.delay_estimated &&
      refinement.delay.correlation >= kKeptDelayCorrelation)
    delay_ = refinement.delay.samples;
  if (!(refinement.after.rms < (1 - settings_.min_improvement) * refinement.before.rms))
    return std::nullopt;
  try {
    validate(PlantModel(refinement.model));
  } catch (const InvalidInput&) {
    return std::nullopt;  // an unstable or degenerate fit is never proposed
  }
  model_ = refinement.model;
  ++proposals_;
  return model_;
}

}  // namespace quell
