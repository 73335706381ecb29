// Shared by the identification tests: synthetic measurements of known plants, their distance
// from the truth, and what FBS makes of a model when the command drives the true plant.
#pragma once

#include <cmath>
#include <complex>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "quell/filter.hpp"
#include "quell/identify.hpp"
#include "quell/job.hpp"
#include "reference.hpp"

namespace quell::testing {

inline std::vector<double> log_spaced(double lo, double hi, int points) {
  std::vector<double> f(static_cast<std::size_t>(points));
  for (int i = 0; i < points; ++i) f[i] = lo * std::pow(hi / lo, i / (points - 1.0));
  return f;
}

/// G(j 2 pi f) of `model` at `f`, with complex Gaussian noise of `noise` * |G| RMS: each of
/// the real and imaginary parts N(0, (noise |G|)^2 / 2), from std::mt19937(seed).
inline FrfData synthetic_frf(const ModalModel& model, const std::vector<double>& f, double noise,
                             unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  FrfData frf;
  frf.frequency_hz = f;
  for (double fk : f) {
    std::complex<double> g = modal_response(model, fk);
    g += noise * std::abs(g) * std::complex<double>(normal(rng), normal(rng)) / std::sqrt(2.0);
    frf.real.push_back(g.real());
    frf.imag.push_back(g.imag());
  }
  return frf;
}

/// The measurement grid of the identification tests: 400 log-spaced points over 1..200 Hz.
inline std::vector<double> seed_grid() {
  return log_spaced(1, 200, 400);
}

inline FrfData seed_frf(const ModalModel& model, double noise, unsigned seed) {
  return synthetic_frf(model, seed_grid(), noise, seed);
}

/// ||G_fit - G_true|| / ||G_true|| at the frequencies `f` that lie in [lo, hi].
inline double relative_rms_vs_truth(const ModalModel& fit, const ModalModel& truth,
                                    const std::vector<double>& f, double lo, double hi) {
  double error = 0, energy = 0;
  for (double fk : f) {
    if (fk < lo || fk > hi) continue;
    const std::complex<double> g = modal_response(truth, fk);
    error += std::norm(modal_response(fit, fk) - g);
    energy += std::norm(g);
  }
  return std::sqrt(error / energy);
}

/// The same at `points` log-spaced frequencies in [lo, hi] (between the measured ones too).
inline double relative_rms_vs_truth(const ModalModel& fit, const ModalModel& truth, double lo,
                                    double hi, int points) {
  return relative_rms_vs_truth(fit, truth, log_spaced(lo, hi, points), lo, hi);
}

/// The small seed job (both axes; Ts = 1 ms, 1001 samples).
inline const CompensationJob& small_seed_job() {
  static const CompensationJob job = load_seed_job("seed_butterfly_job_small.json");
  return job;
}

/// Response of `model` (held input, exact ZOH) to the command u, started at rest at u(0).
inline Eigen::VectorXd respond(const ModalModel& model, const Eigen::VectorXd& u,
                               double sample_time_s) {
  const LinearSystem g = discretize_zoh(to_state_space(PlantModel{model}), sample_time_s);
  return simulate(g, u.array() - u(0)).array() + u(0);
}

/// One axis of FBS judged on the true plant: the command and the tracking error it leaves.
struct FbsOutcome {
  Eigen::VectorXd command;
  Eigen::VectorXd error;  ///< desired - true plant's response to the command
  double rms() const { return std::sqrt(error.squaredNorm() / static_cast<double>(error.size())); }
};

/// FBS of the small seed job with `models` as the plants, judged on the true (seed) plants.
inline std::vector<FbsOutcome> fbs_on_true_plants(const std::vector<ModalModel>& models) {
  CompensationJob job = small_seed_job();
  for (std::size_t a = 0; a < job.axes.size(); ++a) job.axes[a].plant = models[a];
  const CompensationResult res = compensate(job);
  EXPECT_TRUE(res.succeeded()) << res.solver.message;
  std::vector<FbsOutcome> out;
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const Eigen::VectorXd& u = res.axes[a].command;
    const ModalModel& truth = std::get<ModalModel>(small_seed_job().axes[a].plant);
    out.push_back({u, res.axes[a].desired - respond(truth, u, job.sample_time_s)});
  }
  return out;
}

/// The RMS tracking error of each axis of fbs_on_true_plants.
inline std::vector<double> fbs_error_on_true_plants(const std::vector<ModalModel>& models) {
  std::vector<double> rms;
  for (const FbsOutcome& o : fbs_on_true_plants(models)) rms.push_back(o.rms());
  return rms;
}

}  // namespace quell::testing
