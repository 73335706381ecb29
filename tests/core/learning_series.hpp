// A simulated machine and a learning series on it, shared by tests/core/learning_test.cpp and
// the table of tests/bench/learning_table.cpp (issue 16).
#pragma once

#include <random>
#include <string>
#include <vector>

#include "quell/job.hpp"
#include "quell/learning.hpp"
#include "quell/metrics.hpp"

namespace quell::testing {

/// The "machine": the true plant run from rest at command(0), plus white noise of RMS `noise`.
inline Eigen::VectorXd run_on_machine(const ModalModel& truth, const Eigen::VectorXd& command,
                                      double ts, double noise, std::mt19937_64& rng) {
  Eigen::VectorXd y = predict_measurement(truth, command, ts, MeasuredQuantity::kPosition);
  std::normal_distribution<double> n(0.0, 1.0);
  if (noise > 0)
    for (Eigen::Index k = 0; k < y.size(); ++k) y(k) += noise * n(rng);
  return y;
}

/// RMS of x_d - y_true for a command (noise-free: what the part really looks like).
inline double true_error(const ModalModel& truth, const AxisResult& axis, double ts) {
  return rms(axis.desired -
             predict_measurement(truth, axis.command, ts, MeasuredQuantity::kPosition));
}

struct SeriesRun {
  CompensationJob job;                  ///< as solved (plants, learning steps)
  CompensationResult result;            ///< its result
  std::vector<double> true_rms;         ///< per axis
  std::vector<std::string> model_note;  ///< per axis: what the refinement before it said
};

/// Run 0 is `job` as given; run k learns from a measured run of run k-1: each axis' model is
/// refined from the measurement (warm start: the model run k-1 used) and the control points are
/// corrected by the measured error (LearningStep, automatic gain). Stops early on a failed solve.
inline std::vector<SeriesRun> learning_series(const CompensationJob& job,
                                              const std::vector<ModalModel>& truths, double noise,
                                              std::uint64_t seed, int runs) {
  std::mt19937_64 rng(seed);
  std::vector<SeriesRun> out;
  SeriesRun first{job, compensate(job), {}, std::vector<std::string>(job.axes.size())};
  const auto score = [&](SeriesRun& r) {
    for (std::size_t a = 0; a < r.result.axes.size(); ++a)
      r.true_rms.push_back(true_error(truths[a], r.result.axes[a], job.sample_time_s));
  };
  score(first);
  out.push_back(std::move(first));
  for (int k = 1; k <= runs && out.back().result.succeeded(); ++k) {
    const SeriesRun& last = out.back();
    SeriesRun next{last.job, {}, {}, std::vector<std::string>(job.axes.size())};
    for (std::size_t a = 0; a < job.axes.size(); ++a) {
      const AxisResult& axis = last.result.axes[a];
      const Eigen::VectorXd measured =
          run_on_machine(truths[a], axis.command, job.sample_time_s, noise, rng);
      const ModelRefinement m = refine_modal_model(std::get<ModalModel>(last.job.axes[a].plant),
                                                   axis.command, measured, job.sample_time_s);
      const Eigen::VectorXd predicted = predict_measurement(
          m.model, axis.command, job.sample_time_s, MeasuredQuantity::kPosition);
      LearningStep step;
      step.previous_control_points = axis.control_points;
      step.tracking_error = axis.desired - align_measurement(measured, predicted, m.delay.samples);
      step.noise_rms = m.after.rms;
      next.job.axes[a].plant = m.model;
      next.job.axes[a].learning = step;
      next.model_note[a] = m.message.empty() ? "refined" : m.message;
    }
    next.result = compensate(next.job);
    score(next);
    out.push_back(std::move(next));
  }
  return out;
}

}  // namespace quell::testing
