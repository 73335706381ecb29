#include "stream_learning.hpp"

#include <cmath>
#include <string>

#include "quell/error.hpp"
#include "quell/service/log.hpp"

namespace quell::dds {

namespace {

// One learner per axis keeps a window of measurements and up to three of command: 3 s + 9 s
// at 10 kHz, 1 MB per axis at most.
constexpr double kWindowS = 3.0;
constexpr double kFirstFitS = 2.0;  // see OnlineLearningSettings::min_fit_samples

}  // namespace

StreamLearning::StreamLearning(const std::vector<quell::PlantModel>& models,
                               const codec::StreamLearning& options, double sample_time_s) {
  const long second = std::lround(1.0 / sample_time_s);
  OnlineLearningSettings settings{
      .sample_time_s = sample_time_s,
      .window_samples = std::lround(kWindowS / sample_time_s),
      .refit_samples = options.refit_samples > 0 ? options.refit_samples : second,
      .min_fit_samples = std::lround(kFirstFitS / sample_time_s),
      .delay_samples = options.delay_samples};
  for (std::size_t a = 0; a < models.size(); ++a) {
    const std::string field = "axes[" + std::to_string(a) + "].plant";
    const auto* modal = std::get_if<ModalModel>(&models[a]);
    if (!modal)
      throw InvalidInput(field, "online learning refines modal models only (model.type modal)");
    try {
      learners_.emplace_back(*modal, settings);
    } catch (const InvalidInput& error) {
      if (error.field() == "refit_samples" || error.field() == "delay_samples")
        throw InvalidInput("options_json.learning." + error.field(), error.problem());
      throw error.at(field);
    }
  }
}

void StreamLearning::on_commands(const std::vector<std::vector<double>>& commands) {
  for (std::size_t a = 0; a < learners_.size() && a < commands.size(); ++a)
    learners_[a].add_command(commands[a]);
}

void StreamLearning::on_measurement(const MeasurementSegment& segment, const FitRunner& run) {
  if (!segment.quantity().empty() && segment.quantity() != "position")
    throw InvalidInput("quantity", segment.quantity() == "acceleration"
                                       ? "acceleration measurements are not learned online yet"
                                       : "must be \"position\" or \"acceleration\"");
  if (segment.outputs().size() != learners_.size())
    throw InvalidInput("outputs", "has " + std::to_string(segment.outputs().size()) +
                                      " axes; the stream has " + std::to_string(learners_.size()));
  const std::size_t length = segment.outputs().front().size();
  const long first = static_cast<long>(segment.first_sample());
  for (std::size_t a = 0; a < learners_.size(); ++a) {
    const std::string field = "outputs[" + std::to_string(a) + "]";
    if (segment.outputs()[a].size() != length)
      throw InvalidInput(field, "has " + std::to_string(segment.outputs()[a].size()) +
                                    " samples; outputs[0] has " + std::to_string(length));
    try {
      learners_[a].check_measurement(first, segment.outputs()[a]);
    } catch (const InvalidInput& error) {
      if (error.field() == "first_sample") throw;
      // "measured[17]" -> "outputs[1][17]"
      throw InvalidInput(field + error.field().substr(std::string("measured").size()),
                         error.problem());
    }
  }
  for (std::size_t a = 0; a < learners_.size(); ++a) {
    OnlineModelLearner& learner = learners_[a];
    learner.add_measurement(first, segment.outputs()[a]);
    if (!learner.fit_due()) continue;
    auto request = std::make_shared<FitRequest>(learner.next_fit());
    run([request, a, mailbox = mailbox_] {
      std::optional<ModelRefinement> result;
      try {
        result = OnlineModelLearner::run_fit(*request);
      } catch (const std::exception& error) {
        service::log_line("warning", {{"event", "stream_fit_failed"}, {"message", error.what()}});
      }
      const std::lock_guard lock(mailbox->mutex);
      mailbox->done.emplace_back(a, std::move(result));
    });
  }
}

bool StreamLearning::has_results() const {
  const std::lock_guard lock(mailbox_->mutex);
  return !mailbox_->done.empty();
}

bool StreamLearning::apply(std::vector<StreamingCompensator>& axes) {
  std::vector<std::pair<std::size_t, std::optional<ModelRefinement>>> done;
  {
    const std::lock_guard lock(mailbox_->mutex);
    if (mailbox_->done.empty()) return false;
    done.swap(mailbox_->done);
  }
  long first = -1;
  for (auto& [a, result] : done) {
    if (!result) {
      learners_[a].abandon_fit();
      continue;
    }
    const std::optional<ModalModel> better = learners_[a].finish_fit(*result);
    service::log_line("info", {{"event", "stream_fit"},
                               {"axis", a},
                               {"before_rms", result->before.rms},
                               {"after_rms", result->after.rms},
                               {"applied", better.has_value()}});
    if (better) first = std::max(first, axes[a].update_plant(quell::PlantModel(*better)));
  }
  if (first < 0) return true;
  ++revision_;
  revisions_.emplace_back(static_cast<std::uint64_t>(first), revision_);
  if (revisions_.size() > 64) revisions_.pop_front();
  return true;
}

std::uint32_t StreamLearning::revision_of(std::uint64_t sample) const {
  for (auto it = revisions_.rbegin(); it != revisions_.rend(); ++it)
    if (it->first <= sample) return it->second;
  return revisions_.empty() ? 0 : revisions_.front().second - 1;
}

}  // namespace quell::dds
