// The methods compared in the patent-experiment reproduction (bench_patent): uncompensated,
// the input shapers, ZPETC and FBS (full / limited look-ahead), each computed from a model job
// and simulated on the true plants, so that the controller's model may differ from the truth.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "quell/baselines.hpp"
#include "quell/job.hpp"
#include "quell/plant.hpp"

namespace quell::bench {

struct Method {
  enum class Kind { kUncompensated, kShaper, kZpetc, kFbs };
  std::string name;
  Kind kind = Kind::kUncompensated;
  ShaperType shaper = ShaperType::kZv;  ///< kShaper only
  Lookahead lookahead;                  ///< kFbs only
  bool limits = true;                   ///< kFbs only: keep the job's limits (false: drop them)
};

/// Uncompensated, zv .. 3hei, zpetc, FBS full and FBS limited (`limited`), in table order.
std::vector<Method> standard_methods(const Lookahead& limited);

struct AxisOutcome {
  double rms_error = 0;  ///< of x_d - y on the true plant, position units
  double max_error = 0;
  DerivativePeaks command_peak;  ///< FBS: exact (spline); others: finite differences
};

struct Outcome {
  bool ok = true;
  std::string message;  ///< why not ok (FBS solver status)
  std::vector<AxisOutcome> axes;
  double contour_rms = 0, contour_max = 0;  ///< 2+ axes
  double command_cpu_ms = 0;                ///< process CPU time to compute the commands (all axes)
  double solve_ms = 0;  ///< FBS only: solver.solve_ms (wall, excludes the contour metric)
  std::vector<Eigen::VectorXd> commands;
};

/// Computes the method's command for every axis of `model_job` (whose plants are the
/// controller's model) and simulates it on `truth[a]` (deviation form, as the core's
/// evaluate_baseline). `truth` empty: the job's own plants are the truth.
Outcome run_method(const Method& method, const CompensationJob& model_job,
                   const std::vector<PlantModel>& truth = {});

/// Every mode's natural frequency times `frequency_factor` (alpha x factor^2, beta x factor, so
/// each mode keeps its static gain and shape: G'(s) = G(s / factor)) and damping ratio times
/// `damping_factor`.
ModalModel perturbed(const ModalModel& model, double frequency_factor, double damping_factor);

/// Process CPU time (user + system), ms.
double process_cpu_ms();

}  // namespace quell::bench
