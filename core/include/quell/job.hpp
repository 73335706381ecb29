// A compensation job and its result (contracts C2 and C3 as C++ types, no JSON).
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "quell/bspline.hpp"
#include "quell/learning.hpp"
#include "quell/mimo.hpp"
#include "quell/plant.hpp"
#include "quell/spline_search.hpp"

namespace quell {

/// Travel of one axis in absolute position units (not deviations from x_d(0)); a missing side
/// is unlimited. C2 "limits.command.position" / "limits.output.position".
struct TravelRange {
  std::optional<double> min;
  std::optional<double> max;
};

/// Limits on velocity, acceleration, jerk (index r - 1); empty means unlimited.
struct DerivativeLimits {
  std::array<std::optional<double>, 3> by_order;  ///< L_1 (units/s), L_2 (/s^2), L_3 (/s^3)
  /// Travel limits at every sample (claim 4): empty for none, one range for every axis, or one
  /// per axis in the order of CompensationJob::axes. Full look-ahead only.
  std::vector<TravelRange> position;

  std::optional<double>& velocity() { return by_order[0]; }
  std::optional<double>& acceleration() { return by_order[1]; }
  std::optional<double>& jerk() { return by_order[2]; }
  bool any() const { return by_order[0] || by_order[1] || by_order[2]; }
  /// The travel of axis `axis`, if any.
  std::optional<TravelRange> travel(std::size_t axis) const {
    if (position.empty()) return std::nullopt;
    return position.size() == 1 ? position.front() : position.at(axis);
  }
};

/// Eq. 8 and the note after it: |N_r p| <= L_r on the command, |N~_r p| <= L_r on the output.
struct Limits {
  DerivativeLimits command;
  DerivativeLimits output;
  /// Derivative limits only; travel limits are DerivativeLimits::position.
  bool any() const { return command.any() || output.any(); }
  bool any_position() const { return !command.position.empty() || !output.position.empty(); }
};

/// Which norm of the position tracking error e = x_d - y over the samples is minimized
/// (C2 "objective"). kTwo is Eq. 8 (with the Eq. 13 derivative terms); kInf minimizes
/// max_k |e_k| (claim 9) as the linear program min t s.t. -t <= e_k <= t.
enum class ErrorNorm { kTwo, kInf };

struct Objective {
  ErrorNorm norm = ErrorNorm::kTwo;
  /// kTwo only: w of the mix  (1/(E+1)) ||e||^2 + w max_k e_k^2  (both position units^2), 0
  /// for the plain 2-norm; large w approaches kInf.
  double max_error_weight = 0;
  bool uses_max_error() const { return norm == ErrorNorm::kInf || max_error_weight > 0; }
};

enum class LookaheadMode { kFull, kLimited };

struct Lookahead {
  LookaheadMode mode = LookaheadMode::kFull;
  int window_samples = 0;  ///< W, limited mode only
  int commit_samples = 0;  ///< B <= W, limited mode only
};

struct AxisJob {
  std::string name;
  Eigen::VectorXd desired;  ///< x_d(0..E), position units
  PlantModel plant;
  /// Iterative learning from a measured run of an earlier command of the same job (C2
  /// "learn_from"); full look-ahead only. The target becomes N~ p_k + L e_k (see LearningStep).
  std::optional<LearningStep> learning;
};

/// Claim 11: axes whose dynamics are coupled (C2 "coupled[g]"), solved jointly through one
/// MIMO plant. Input j and output j of the plant are the axis named axes[j]; the per-axis plant
/// of a grouped axis is not used (its per-axis comparison takes the diagonal channel G_jj).
struct CoupledGroup {
  std::vector<std::string> axes;  ///< names from CompensationJob::axes, at least 2
  MimoPlantModel plant;
};

struct CompensationJob {
  double sample_time_s = 0;     ///< Ts, s
  std::vector<AxisJob> axes;    ///< one plant per axis
  SplineSpec spline;            ///< C2 "spline"
  Limits limits;                ///< C2 "limits"
  Objective objective;          ///< C2 "objective"
  int initial_derivatives = 2;  ///< command derivatives 0..k at t=0 equal the desired's; -1: none
  std::array<double, 3> tracking_weights{0, 0, 0};  ///< alpha_1..alpha_3 of Eq. 13, s^r
  double settle_s = 0;  ///< hold at the last desired value after the move, s; the spline gets
                        ///< extra knot spans of the move's length over the hold
  Lookahead lookahead;
  /// C2 "compare": baselines to evaluate on the same axes after a successful solve, each one of
  /// "zv", "mzv", "zvd", "ei", "2hei", "3hei" (input shapers, quell/baselines.hpp) or "zpetc";
  /// empty (the default) for none.
  std::vector<std::string> compare;
  /// C2 "coupled": groups of axes solved jointly (full or limited look-ahead); empty for none.
  std::vector<CoupledGroup> coupled;
};

/// Peak magnitudes of the command's derivatives.
struct DerivativePeaks {
  double velocity = 0;
  double acceleration = 0;
  double jerk = 0;
};

/// How a baseline command (quell/baselines.hpp) tracks on the discretized plant.
struct BaselineMetrics {
  double rms_error = 0;          ///< RMS of x_d - y over the samples, position units
  double max_error = 0;          ///< max |x_d - y|, position units
  DerivativePeaks command_peak;  ///< of the command, by central finite differences
};

struct AxisMetrics {
  double rms_error = 0;
  double max_error = 0;
  double uncompensated_rms_error = 0;
  double uncompensated_max_error = 0;
  DerivativePeaks command_peak;                ///< of the compensated command (spline, exact)
  DerivativePeaks uncompensated_command_peak;  ///< of the desired (finite differences)
};

struct AxisResult {
  std::string name;
  Eigen::VectorXd desired;               ///< with the settle hold appended
  Eigen::VectorXd command;               ///< x_dm* = N p*
  Eigen::VectorXd predicted_output;      ///< plant response to the command
  Eigen::VectorXd uncompensated_output;  ///< plant response to the desired itself
  Eigen::VectorXd control_points;        ///< p*
  std::vector<std::complex<double>> non_minimum_phase_zeros;  ///< of the continuous plant
  AxisMetrics metrics;
  /// One per name in CompensationJob::compare, in its order: the baseline's command on the
  /// desired with the settle hold, through the same discretized plant.
  std::vector<std::pair<std::string, BaselineMetrics>> baselines;
  std::optional<LearningReport> learning;  ///< set when the axis had a LearningStep
};

struct ContourMetrics {
  double rms_error = 0;
  double max_error = 0;
  double uncompensated_rms_error = 0;
  double uncompensated_max_error = 0;
};

/// Output `output`'s response to the compensated command of input `input` (i != j), as a
/// deviation from rest: what the joint solve compensates and a per-axis solve cannot see.
struct CouplingTerm {
  std::string output;
  std::string input;
  double rms = 0;          ///< RMS over the samples, position units
  double peak = 0;         ///< max magnitude, position units
  Eigen::VectorXd series;  ///< one value per sample
};

/// How per-axis FBS (each axis on its diagonal channel G_jj alone) tracks on the coupled plant.
struct PerAxisFbsMetrics {
  std::string axis;
  double rms_error = 0;
  double max_error = 0;
};

struct CoupledGroupResult {
  std::vector<std::string> axes;
  /// Per-axis FBS through the coupled plant, for comparison; empty when that solve failed.
  std::vector<PerAxisFbsMetrics> per_axis_fbs;
  std::string per_axis_fbs_message;          ///< why per_axis_fbs is empty
  std::vector<CouplingTerm> cross_coupling;  ///< every ordered pair (output, input), i != j
  Lookahead lookahead;                       ///< the job's look-ahead, which the joint solve used
  long windows = 0;  ///< limited look-ahead: windows of the joint solve; 0 when full
};

enum class SolverStatus { kOptimal, kInfeasible, kMaxIterations, kIllConditioned, kCancelled };
const char* to_string(SolverStatus status);

struct SolverSummary {
  SolverStatus status = SolverStatus::kOptimal;
  int iterations = 0;
  double solve_ms = 0;  ///< validation to predicted outputs, all axes; not the contour metric
  std::string message;  ///< why, when not optimal (names the limit and the time)
  double condition_estimate = 0;  ///< reciprocal condition of the scaled normal matrix (worst axis)
};

struct CompensationResult {
  double sample_time_s = 0;
  std::vector<AxisResult> axes;
  std::optional<ContourMetrics> contour;  ///< for 2+ axes
  SolverSummary solver;
  std::optional<SplineSearchReport> spline_search;  ///< when the job searched its spline
  std::vector<CoupledGroupResult> coupled;          ///< one per CompensationJob::coupled group
  bool succeeded() const { return solver.status == SolverStatus::kOptimal; }
};

/// Called from the solving thread with the fraction of the work done (0..1); returning false
/// cancels the job at the next axis or look-ahead window (status kCancelled, no axes).
using ProgressCallback = std::function<bool(double fraction_done)>;

/// Validates the whole job (throws InvalidInput with a C2 field path such as
/// "axes[1].desired[17]" before any work) and compensates every axis.
CompensationResult compensate(const CompensationJob& job, const ProgressCallback& progress = {});

/// Validation alone, used by front ends to refuse a job before queueing it.
void validate(const CompensationJob& job);

/// What compensate(job) and a result of it will hold in memory, estimated from the expanded
/// job (samples with the settle hold, axes, the basis orders sampled, the normal equations'
/// form) before it runs, so that a front end can refuse it with the field that drives it.
struct MemoryEstimate {
  double bytes = 0;   ///< peak, solve and its result (the C3 JSON included)
  std::string field;  ///< "axes[i].desired", "settle_s" or "spline.control_points"
};
/// The job must be valid (validate()).
MemoryEstimate estimate_memory(const CompensationJob& job);

}  // namespace quell
