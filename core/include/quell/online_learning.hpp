// Online model learning for one streamed axis: the emitted command and the measured output
// come back sample by sample; every so often the modal model is refined on the latest window
// (refine_modal_model) and proposed when it predicts that window better. No threads: the
// expensive step (run_fit) is a pure function that the caller may run anywhere.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <Eigen/Dense>

#include "quell/learning.hpp"
#include "quell/plant.hpp"

namespace quell {

struct OnlineLearningSettings {
  double sample_time_s = 0;     ///< Ts, s
  long window_samples = 30000;  ///< latest measured samples a fit uses (and all that is kept)
  long refit_samples = 10000;   ///< new measured samples between two fits, <= window_samples
  /// Measured samples the first fit waits for, <= window_samples: a fit of 1 s of the seed
  /// stream with 1 um of noise left the X axis' close 42.5/42.6 Hz pair so far off that the
  /// look-ahead with it tracked worse than the nominal model (0.18 mm against 0.08 mm).
  long min_fit_samples = 20000;
  /// Known measurement delay; else the first confident estimate.
  std::optional<long> delay_samples;
  long max_delay_samples = 200;  ///< search range of that estimate
  MeasuredQuantity quantity = MeasuredQuantity::kPosition;
  /// Propose when after.rms < (1 - this) * before.rms. 0: refine_modal_model's test decides (a
  /// fit is proposed when it predicts its window better than the current model, both with the
  /// window's initial state fitted, beyond what fitting noise explains).
  double min_improvement = 0.0;
  int max_iterations = 60;  ///< Levenberg-Marquardt steps per fit
};

/// Everything a fit needs, copied out of the learner (so it can run on another thread).
struct FitRequest {
  ModalModel start;          ///< warm start: the current model
  Eigen::VectorXd command;   ///< executed command over the window
  Eigen::VectorXd measured;  ///< measured output over the window
  long first_sample = 0;     ///< stream sample of the window's first sample
  double sample_time_s = 0;
  /// A window after the stream's start begins mid-motion: estimate_initial_state is set.
  RefineOptions options;
};

class OnlineModelLearner {
 public:
  /// Throws InvalidInput naming the field for bad settings or an invalid model.
  OnlineModelLearner(const ModalModel& model, const OnlineLearningSettings& settings);

  /// Emitted command samples, in order from stream sample 0.
  void add_command(std::span<const double> command);
  /// Throws InvalidInput what add_measurement() would refuse: "first_sample" (overlapping
  /// what came before, or beyond the command sent), "measured[17]" (not finite).
  void check_measurement(long first_sample, std::span<const double> measured) const;
  /// Measured output for command samples first_sample, first_sample + 1, ...; a gap after the
  /// previous measurements starts the window anew. Checks first (and changes nothing on error).
  void add_measurement(long first_sample, std::span<const double> measured);

  /// Whether refit_samples new measured samples came since the last fit and none is running.
  bool fit_due() const;
  /// The data of the next fit; marks it running until finish_fit().
  FitRequest next_fit();
  /// refine_modal_model on the request (50-300 ms; pure, thread-safe).
  static ModelRefinement run_fit(const FitRequest& request);
  /// Takes a fit's result: the refined model when it predicts the window better by the
  /// margin (it becomes the warm start of the next fit), else nothing. Keeps the first
  /// estimated delay.
  std::optional<ModalModel> finish_fit(const ModelRefinement& refinement);
  /// A fit that threw (the data did not suit refine_modal_model): the next one may start.
  void abandon_fit() { running_ = false; }

  const ModalModel& model() const { return model_; }
  std::optional<long> delay_samples() const { return delay_; }
  int fits() const { return fits_; }
  int proposals() const { return proposals_; }
  long command_samples() const { return command_end(); }
  long measured_samples() const { return measured_end(); }
  /// Samples held; bounded by a window of measurements and three of command.
  std::size_t retained_values() const { return command_.size() + measured_.size(); }

 private:
  long command_end() const { return command_base_ + static_cast<long>(command_.size()); }
  long measured_end() const { return measured_base_ + static_cast<long>(measured_.size()); }
  void trim();

  ModalModel model_;
  OnlineLearningSettings settings_;
  std::optional<long> delay_;
  std::vector<double> command_, measured_;  // from command_base_ / measured_base_
  long command_base_ = 0, measured_base_ = 0;
  long measured_at_last_fit_ = 0;
  bool running_ = false;
  int fits_ = 0, proposals_ = 0;
};

}  // namespace quell
