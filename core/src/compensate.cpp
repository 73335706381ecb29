// Job validation and the full look-ahead FBS solve of each axis (Eq. 8-13 without limits).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>

#include "compare.hpp"
#include "coupled_solve.hpp"
#include "job_spline.hpp"
#include "limits_ipm.hpp"
#include "objective_inf.hpp"
#include "qp_status.hpp"
#include "quell/baselines.hpp"
#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/job.hpp"
#include "quell/least_squares.hpp"
#include "quell/limits.hpp"
#include "quell/lookahead.hpp"
#include "quell/metrics.hpp"
#include "quell/qp.hpp"
#include "structured_normal.hpp"
#include "travel_limits.hpp"

namespace quell {
namespace {

constexpr int kMaxTrackedDerivative = 3;
/// From this many control points on, full look-ahead factors H in stage form (O(n)) instead of
/// densely (O(n^3)): the measured crossover, tests/bench/README.md.
constexpr int kStructuredMinControlPoints = 250;
/// lambda of a LearningStep that does not give one: conditioning only.
constexpr double kDefaultLearningRegularization = 1e-6;

int settle_samples(const CompensationJob& job) {
  return static_cast<int>(std::llround(job.settle_s / job.sample_time_s));
}

int total_samples(const CompensationJob& job) {
  return static_cast<int>(job.axes.front().desired.size()) + settle_samples(job);
}

/// The spline over move + settle hold. A control point count describes the move; the hold gets
/// knot spans of the same length, so asking for a settle never coarsens the move's command.
Spline spline_for_horizon(const CompensationJob& job) {
  const int move = static_cast<int>(job.axes.front().desired.size());
  const int hold = settle_samples(job);
  SplineSpec spec = job.spline;
  if (spec.control_points && hold > 0) {
    const int spans = *spec.control_points - spec.degree;
    *spec.control_points += static_cast<int>(std::llround(spans * double(hold) / (move - 1)));
  }
  return make_spline(spec, move + hold);
}

/// x_d followed by the settle hold at its last value.
Eigen::VectorXd extended_desired(const AxisJob& axis, int hold) {
  Eigen::VectorXd x(axis.desired.size() + hold);
  x.head(axis.desired.size()) = axis.desired;
  x.tail(hold).setConstant(axis.desired(axis.desired.size() - 1));
  return x;
}

void validate_limit(const std::optional<double>& v, const std::string& field) {
  if (v && !(std::isfinite(*v) && *v > 0))
    throw InvalidInput(field, "must be a number > 0 or null");
}

/// Command derivatives 0..r at t = 0 that the initial conditions prescribe: the desired's own,
/// by one-sided second-order differences (Eq. 11).
Eigen::VectorXd desired_initial_derivatives(const Eigen::VectorXd& x, double ts, int r) {
  Eigen::VectorXd z(r + 1);
  if (r < 0) return z;  // initial_conditions.derivatives -1: nothing is prescribed
  const auto at = [&](Eigen::Index k) { return x(std::min<Eigen::Index>(k, x.size() - 1)); };
  z(0) = x(0);
  if (r >= 1) z(1) = (-3 * at(0) + 4 * at(1) - at(2)) / (2 * ts);
  if (r >= 2) z(2) = (2 * at(0) - 5 * at(1) + 4 * at(2) - at(3)) / (ts * ts);
  if (r >= 3)
    z(3) = (-5 * at(0) + 18 * at(1) - 24 * at(2) + 14 * at(3) - 3 * at(4)) / (2 * ts * ts * ts);
  return z;
}

/// Highest derivative order with a tracking weight (0: position only).
int highest_weighted_order(const CompensationJob& job) {
  int order = 0;
  for (int r = 1; r <= kMaxTrackedDerivative; ++r)
    if (job.tracking_weights[r - 1] > 0) order = r;
  return order;
}

/// Basis derivatives the solve reads: the window solver bounds every order, the full
/// look-ahead least squares and limits only the weighted and limited ones. Each sampled order
/// holds E x (m + 1) values (4.8 MB at 10^5 samples, first touch is slow; 0.5 GB at 10^7), so
/// the others are not sampled.
int sampled_derivatives(const CompensationJob& job) {
  if (job.lookahead.mode == LookaheadMode::kLimited) return kMaxTrackedDerivative;
  int order = highest_weighted_order(job);
  for (int r = 1; r <= kMaxTrackedDerivative; ++r)
    if (job.limits.command.by_order[r - 1] || job.limits.output.by_order[r - 1])
      order = std::max(order, r);
  return order;
}

}  // namespace

namespace detail {
int& structured_min_control_points() {
  // Measured crossover (tests/bench/README.md, "Full look-ahead at any length").
  static int threshold = kStructuredMinControlPoints;
  return threshold;
}
}  // namespace detail

namespace {

/// Full look-ahead takes the O(n) stage form from the crossover on; below it the dense
/// Cholesky is faster. Learning with limits stays dense (its QP reads the regularized H).
bool use_structured(const AxisJob& axis, const std::vector<TrackingTerm>& terms,
                    bool with_learning = false) {
  return (with_learning || !axis.learning) &&
         terms.front().basis->cols >= detail::structured_min_control_points() &&
         detail::structured_form_applies(terms);
}

constexpr const char* kRankDeficient = "the filtered basis is numerically rank deficient";

struct AxisSolve {
  AxisResult result;
  double rcond = 0;
  SolverStatus status = SolverStatus::kIllConditioned;
  std::string message;
  int iterations = 0;
};

/// The normal equations of the axis; with a LearningStep, those of
/// ||N~ (p - p_k) - L e_k||^2 + lambda s ||p - p_k||^2 (deviation form, p_k' = p_k - u0): the
/// position target N~ p_k' + L e_k is linear in L, so L is chosen after the projection of e_k
/// is known, without a second Gramian.
/// The step's gain L and regularization once ||P e_k||^2 = b_e^T H^-1 b_e (`projected`) is
/// known; `dof` free coefficients.
LearningReport learning_report(const LearningStep& step, double projected, double dof) {
  LearningReport report;
  report.noise_rms = step.noise_rms;
  report.error_rms = rms(step.tracking_error);
  const double samples = static_cast<double>(step.tracking_error.size());
  report.projected_rms = std::sqrt(projected / samples);
  if (step.gain) {
    report.gain = *step.gain;
  } else {
    // Positive-part James-Stein shrinkage: noise of RMS sigma puts about dof sigma^2 into
    // ||P e||^2; a step must carry twice that to be taken, and is shrunk towards 0 as it
    // nears it, so that a converged series settles instead of walking with the noise.
    const double noise = 2.0 * dof * step.noise_rms * step.noise_rms;
    report.gain = projected > 0 ? std::clamp(1.0 - noise / projected, 0.0, 1.0) : 0.0;
  }
  report.regularization = step.regularization.value_or(kDefaultLearningRegularization);
  return report;
}

/// The normal equations of the axis; with a LearningStep, those of
/// ||N~ (p - p_k) - L e_k||^2 + lambda s ||p - p_k||^2 (deviation form, p_k' = p_k - u0): the
/// position target N~ p_k' + L e_k is linear in L, so L is chosen after the projection of e_k
/// is known, without a second Gramian.
NormalEquations learning_normal_equations(const LinearSystem& plant, const SampledBasis& basis,
                                          std::vector<TrackingTerm> terms, const AxisJob& axis,
                                          double u0, int fixed_rows, AxisSolve& out) {
  if (!axis.learning) return build_normal_equations(plant, terms);
  const LearningStep& step = *axis.learning;
  const Eigen::VectorXd pk = step.previous_control_points.array() - u0;
  terms.front().target = simulate(plant, basis.N(0) * pk);  // N~ p_k': the model's last output
  NormalEquations ne = build_normal_equations(plant, terms);
  const Eigen::VectorXd b_e = filtered_transpose_times(plant, basis.N(0), step.tracking_error);
  // ||P e_k||^2 = b_e^T H^-1 b_e: the part of the measured error the spline can act on.
  const ScaledCholesky factor(ne.H);
  double projected = 0;
  if (factor.ok) {
    const Eigen::VectorXd scaled = factor.d.cwiseProduct(b_e);
    projected = std::max(0.0, scaled.dot(factor.llt.solve(scaled)));
  }
  const LearningReport report =
      learning_report(step, projected, static_cast<double>(basis.N(0).cols - fixed_rows));
  ne.b += report.gain * b_e;
  const double s = ne.H.diagonal().mean();
  ne.H.diagonal().array() += report.regularization * s;
  ne.b += report.regularization * s * pk;
  out.result.learning = report;
  return ne;
}

/// The same on the stage form: `factor` is built here (of H, then refactored with the
/// regularization on its diagonal) and b returned; empty when cancelled.
std::optional<Eigen::VectorXd> structured_normal_equations(
    const LinearSystem& plant, const SampledBasis& basis, std::vector<TrackingTerm> terms,
    const AxisJob& axis, double u0, int fixed_rows, const std::function<bool(double)>& progress,
    std::optional<detail::StructuredNormal>& factor, AxisSolve& out) {
  Eigen::VectorXd pk;
  if (axis.learning) {
    pk = axis.learning->previous_control_points.array() - u0;
    terms.front().target = simulate(plant, basis.N(0) * pk);
  }
  factor.emplace(plant, terms, progress);
  if (factor->cancelled()) return std::nullopt;
  Eigen::VectorXd b = normal_right_hand_side(plant, terms);
  if (!axis.learning) return b;
  const LearningStep& step = *axis.learning;
  const Eigen::VectorXd b_e = filtered_transpose_times(plant, basis.N(0), step.tracking_error);
  const double projected = factor->ok() ? std::max(0.0, b_e.dot(factor->solve(b_e))) : 0.0;
  const LearningReport report =
      learning_report(step, projected, static_cast<double>(basis.N(0).cols - fixed_rows));
  b += report.gain * b_e;
  // lambda s on the diagonal: p_j's entry in the span block where it is eliminated (the last
  // for j >= m, the first span's for j < m).
  const double s = factor->diagonal().mean();
  const int m = factor->degree(), w = m + 1;
  const Eigen::Index n = factor->size();
  Eigen::MatrixXd diagonal = Eigen::MatrixXd::Zero(w * w, n - m);
  for (Eigen::Index j = 0; j < n; ++j) {
    const Eigen::Index span = j < m ? 0 : j - m, local = j < m ? j : m;
    diagonal(local * (w + 1), span) += report.regularization * s;
  }
  factor->refactor(diagonal, /*estimate_condition=*/true);
  b += report.regularization * s * pk;
  out.result.learning = report;
  return b;
}

/// The max-error objective from the 2-norm solution p2 under the same limits (which proves
/// them feasible); empty, with out's status and message set, when it fails.
std::optional<Eigen::VectorXd> solve_max_error_axis(
    const CompensationJob& job, const SampledBasis& basis, const LinearSystem& plant,
    const std::vector<TrackingTerm>& terms, const EqualityConstraints& eq,
    const detail::TravelLimitConstraints& travel, double travel_scale, double u0,
    const Eigen::VectorXd& p2, const std::function<bool(double)>& progress, AxisSolve& out) {
  // Dense filtered bases: the error's, and the output derivative limits' (estimate_memory).
  std::vector<Eigen::MatrixXd> dense;
  dense.reserve(4);  // at most N~ and three G N_r; the row families point into it
  dense.push_back(filtered_basis_dense(plant, basis.N(0)));
  detail::MaxErrorProblem problem;
  problem.N_tilde = &dense.front();
  problem.d = terms.front().target;
  problem.eq = eq;
  static const char* names[] = {"velocity", "acceleration", "jerk"};
  char buf[160];
  for (int r = 1; r <= kMaxTrackedDerivative; ++r) {
    if (const auto& L = job.limits.command.by_order[r - 1]) {
      std::snprintf(buf, sizeof buf, "limits.command.%s (%g)", names[r - 1], *L);
      problem.limits.push_back({&basis.N(r), nullptr, -*L, *L, buf});
    }
    if (const auto& L = job.limits.output.by_order[r - 1]) {
      dense.push_back(filtered_basis_dense(plant, basis.N(r)));
      std::snprintf(buf, sizeof buf, "limits.output.%s (%g)", names[r - 1], *L);
      problem.limits.push_back({nullptr, &dense.back(), -*L, *L, buf});
    }
  }
  const auto travel_family = [&](const std::optional<TravelRange>& range, const BandedMatrix* Nb,
                                 const Eigen::MatrixXd* Nd, const char* name) {
    if (!range) return;
    const auto shift = [&](const std::optional<double>& v) {
      return v ? std::optional<double>(*v - u0) : std::nullopt;  // absolute -> deviation
    };
    problem.limits.push_back({Nb, Nd, shift(range->min), shift(range->max), name});
  };
  travel_family(travel.command(), &basis.N(0), nullptr, "limits.command.position");
  travel_family(travel.output(), nullptr, &dense.front(), "limits.output.position");
  NormalEquations l2;
  if (job.objective.max_error_weight > 0) {
    l2 = build_normal_equations(plant, terms);
    problem.l2 = &l2;
    problem.max_weight = job.objective.max_error_weight;
  }
  problem.keep_going = [&] { return !progress || progress(0.9); };
  const detail::MaxErrorResult result = detail::solve_max_error(problem, p2);
  out.iterations += result.iterations;
  if (result.cancelled) {
    out.status = SolverStatus::kCancelled;
    out.message = result.message;
    return std::nullopt;
  }
  if (!result.converged) {
    out.status = SolverStatus::kMaxIterations;
    out.message = result.message;
    return std::nullopt;
  }
  // As after the QP: a command that breaks a limit must never leave the solver.
  const bool kinematic_ok =
      !job.limits.any() || KinematicLimitConstraints(basis, plant, job.limits, job.sample_time_s)
                                   .worst_ratio(result.p) <= 1 + 1e-6;
  if (!kinematic_ok || (travel.any() && travel.worst_excess(result.p) > 1e-6 * travel_scale)) {
    out.status = SolverStatus::kInfeasible;
    out.message = "internal check failed: a limit is exceeded after the max-error solve";
    return std::nullopt;
  }
  return result.p;
}

AxisSolve solve_axis(const CompensationJob& job, const AxisJob& axis, std::size_t axis_index,
                     const Spline& spline, const SampledBasis& basis, const LinearSystem& plant,
                     const std::function<bool(double)>& progress) {
  const double ts = job.sample_time_s;
  AxisSolve out;
  AxisResult& r = out.result;
  r.name = axis.name;
  r.desired = extended_desired(axis, settle_samples(job));

  // Deviation form: the axis rests at u0 = x_d(0) and the plant maps deviations from it,
  // y = u0 + G(u - u0), so an offset of the whole trajectory changes nothing. By the
  // partition of unity N p - u0 = N (p - u0 1): solve for p' = p - u0 1.
  const double u0 = r.desired(0);
  std::vector<TrackingTerm> terms;
  terms.push_back({&basis.N(0), r.desired.array() - u0, 1.0});
  Eigen::VectorXd derivative;  // copied only when weighted: E doubles of fresh memory
  if (highest_weighted_order(job) > 0) derivative = r.desired;
  for (int order = 1; order <= highest_weighted_order(job); ++order) {
    derivative = gradient(derivative, ts);
    if (job.tracking_weights[order - 1] > 0)
      terms.push_back({&basis.N(order), derivative, job.tracking_weights[order - 1]});
  }

  EqualityConstraints eq;
  const int c = job.initial_derivatives + 1;
  eq.Q = Eigen::MatrixXd::Zero(c, spline.control_points());
  eq.z = desired_initial_derivatives(r.desired, ts, job.initial_derivatives);
  if (c > 0) eq.z(0) -= u0;
  if (c > 0) {  // rows of N_0 .. N_(c-1) at t = 0, which the basis may not have sampled
    const BasisPoint start = evaluate_basis(spline, 0.0, c - 1);
    double time_scale = 1;  // d/dt = (1/T) d/dxi
    for (int order = 0; order < c; ++order, time_scale /= basis.duration_s)
      eq.Q.row(order).segment(start.first, spline.degree + 1) = start.ders.row(order) * time_scale;
  }
  // Travel limits in absolute position, relative to the desired's own size (claim 4).
  const double travel_scale = std::max(1e-300, max_abs(r.desired));
  detail::TravelLimitConstraints travel(basis.N(0), plant, job.limits.command.travel(axis_index),
                                        job.limits.output.travel(axis_index), u0, ts, travel_scale);
  Eigen::VectorXd p;  // p' = p - u0 1
  if (job.lookahead.mode == LookaheadMode::kLimited) {
    std::vector<WindowSignal> signals{{0, 1.0, std::nullopt}};
    std::vector<Eigen::VectorXd> targets{terms.front().target};
    Eigen::VectorXd derivative_r = r.desired;
    for (int order = 1; order <= kMaxTrackedDerivative; ++order) {
      derivative_r = gradient(derivative_r, ts);
      const double w = job.tracking_weights[order - 1];
      const auto& limit = job.limits.output.by_order[order - 1];
      if (w > 0 || limit) {
        signals.push_back({order, w, limit});
        targets.push_back(derivative_r);
      }
    }
    const SampledColumns columns(basis, spline);
    const WindowedResult wr = solve_windowed(
        plant, columns, spline.control_points(), signals, targets, eq.z, job.limits.command,
        {job.lookahead.window_samples, job.lookahead.commit_samples}, ts, progress);
    out.status = wr.status;
    out.iterations = static_cast<int>(wr.stats.windows) + wr.stats.qp_iterations;
    out.rcond = 1.0;
    if (wr.status != SolverStatus::kOptimal) {
      out.message = wr.message;
      return out;
    }
    p = wr.p;
  } else if (!job.limits.any() && !travel.any()) {
    LeastSquaresSolution sol;
    if (use_structured(axis, terms, /*with_learning=*/true)) {
      std::optional<detail::StructuredNormal> factor;
      const std::optional<Eigen::VectorXd> b = structured_normal_equations(
          plant, basis, terms, axis, u0, c,
          [&](double f) { return !progress || progress(0.9 * f); }, factor, out);
      if (!b) {
        out.status = SolverStatus::kCancelled;
        out.message = "cancelled";
        return out;
      }
      if (factor->ok()) sol = solve_equality_constrained(*factor, *b, eq);
      sol.rcond = factor->rcond();
    } else {
      const NormalEquations ne = learning_normal_equations(plant, basis, terms, axis, u0, c, out);
      sol = solve_equality_constrained(ne, eq);
    }
    out.rcond = sol.rcond;
    if (!sol.ok) {
      out.message = std::string(kRankDeficient) + " (reciprocal condition " +
                    std::to_string(sol.rcond) +
                    "); use fewer control points or a wider knot spacing";
      return out;
    }
    p = sol.p;
    out.iterations = 1;
  } else {
    // The initial conditions fix the command's first derivatives: a limit below them can
    // never be met, and saying so at t = 0 is clearer than the QP's blocking constraint.
    static const char* names[] = {"velocity", "acceleration", "jerk"};
    for (int order = 1; order <= job.initial_derivatives; ++order) {
      const auto& limit = job.limits.command.by_order[order - 1];
      if (limit && std::abs(eq.z(order)) > *limit) {
        out.status = SolverStatus::kInfeasible;
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "limits.command.%s (%g) is below the initial %s %g that the initial "
                      "conditions require at t = 0 s",
                      names[order - 1], *limit, names[order - 1], std::abs(eq.z(order)));
        out.message = buf;
        return out;
      }
    }
    KinematicLimitConstraints kinematic(basis, plant, job.limits, ts);
    detail::OracleUnion limits({&kinematic, &travel});
    QpResult qp;
    if (use_structured(axis, terms)) {
      detail::StructuredNormal factor(plant, terms,
                                      [&](double f) { return !progress || progress(0.3 * f); });
      if (factor.cancelled()) {
        out.status = SolverStatus::kCancelled;
        out.message = "cancelled";
        return out;
      }
      out.rcond = factor.rcond();
      if (factor.ok()) {
        const Eigen::VectorXd b = normal_right_hand_side(plant, terms);
        bool solved = false;
        if (!job.limits.output.any() && !travel.any() &&
            factor.size() >= detail::ipm_min_control_points()) {
          // Command limits touch one knot span per row: the interior-point method keeps the
          // stage form (O(n) per step); the dual active set needs O(n q) per active row.
          std::vector<detail::BandLimit> rows;
          for (int order = 1; order <= kMaxTrackedDerivative; ++order)
            if (const auto& limit = job.limits.command.by_order[order - 1])
              rows.push_back({&basis.N(order), *limit});
          const detail::IpmResult ipm = detail::solve_band_limits_ipm(
              factor, b, eq, rows, [&](double f) { return !progress || progress(0.3 + 0.6 * f); });
          if (ipm.cancelled) {
            out.status = SolverStatus::kCancelled;
            out.message = "cancelled";
            return out;
          }
          if (ipm.converged && kinematic.worst_ratio(ipm.p) <= 1 + 1e-9) {
            qp.status = QpStatus::kOptimal;
            qp.p = ipm.p;
            qp.iterations = ipm.iterations;
            solved = true;
          } else {
            factor.refactor({});  // back to H for the active-set method and its messages
          }
        }
        // The active set grows with the trajectory (every binding stretch adds rows): a cap
        // that suits 10^4 samples would stop a long job that is converging.
        if (!solved)
          qp = solve_qp(factor, b, eq, limits,
                        {.max_iterations = std::max(QpSettings{}.max_iterations,
                                                    4 * static_cast<int>(factor.size())),
                         .keep_going = [&] { return !progress || progress(0.3); }});
      } else {
        qp.message = kRankDeficient;
      }
    } else {
      const NormalEquations ne = learning_normal_equations(plant, basis, terms, axis, u0, c, out);
      qp = solve_qp(ne, eq, limits, {.keep_going = [&] { return !progress || progress(0.0); }});
    }
    out.iterations = qp.iterations;
    out.status = detail::to_solver_status(qp.status);
    if (qp.status != QpStatus::kOptimal) {
      out.message = qp.message;
      return out;
    }
    // The QP guarantees this; a command that breaks a limit must never leave the solver.
    if (kinematic.worst_ratio(qp.p) > 1 + 1e-6 || travel.worst_excess(qp.p) > 1e-6 * travel_scale) {
      out.status = SolverStatus::kInfeasible;
      out.message = "internal check failed: a limit is exceeded after the limit solve";
      return out;
    }
    p = qp.p;
  }
  if (job.objective.uses_max_error()) {
    const std::optional<Eigen::VectorXd> q = solve_max_error_axis(
        job, basis, plant, terms, eq, travel, travel_scale, u0, p, progress, out);
    if (!q) return out;
    p = *q;
  }
  out.status = SolverStatus::kOptimal;
  if (r.learning) {  // what the step changed in the model's prediction
    const Eigen::VectorXd pk = axis.learning->previous_control_points.array() - u0;
    r.learning->step_rms = rms(simulate(plant, basis.N(0) * (p - pk)));
  }
  r.control_points = p.array() + u0;
  r.command = basis.N(0) * r.control_points;
  // In place where possible: every temporary of E samples is fresh memory (0.8 MB at 10^5
  // samples), and first touches are slow on small VMs.
  r.predicted_output = simulate(plant, basis.N(0) * p);
  r.predicted_output.array() += u0;
  r.uncompensated_output = simulate(plant, terms.front().target);  // x_d - u0
  r.uncompensated_output.array() += u0;
  AxisMetrics& m = r.metrics;
  Eigen::VectorXd error = r.desired - r.predicted_output;
  m.rms_error = rms(error);
  m.max_error = max_abs(error);
  error = r.desired - r.uncompensated_output;  // same size: no new allocation
  m.uncompensated_rms_error = rms(error);
  m.uncompensated_max_error = max_abs(error);
  // Where limits bound N_r p, report exactly those values; else from the spline directly.
  const int sampled = static_cast<int>(basis.derivatives.size()) - 1;
  const std::vector<double> peaks =
      sampled < kMaxTrackedDerivative
          ? command_derivative_peaks(spline, r.control_points, static_cast<int>(r.command.size()),
                                     ts, kMaxTrackedDerivative)
          : std::vector<double>(kMaxTrackedDerivative, 0.0);
  const auto peak = [&](int order) {
    return order <= sampled ? max_abs(basis.N(order) * r.control_points) : peaks[order - 1];
  };
  m.command_peak = {peak(1), peak(2), peak(3)};
  m.uncompensated_command_peak = finite_difference_peaks(r.desired, ts);
  // A window recursion on a badly conditioned spline can blow up without any single window
  // looking singular: never report such a command as optimal.
  const double scale = 1.0 + max_abs(r.desired.array() - u0);
  if (!r.command.allFinite() || !r.predicted_output.allFinite() ||
      max_abs(r.command - r.desired) > 1e3 * scale) {
    out.status = SolverStatus::kIllConditioned;
    out.message = "the solution diverged (command departs from the desired by " +
                  std::to_string(max_abs(r.command - r.desired)) +
                  "); use a wider knot spacing or a longer look-ahead window";
    return out;
  }
  if (job.limits.any() && m.rms_error > m.uncompensated_rms_error)
    out.message =
        "the limits bind so hard that the compensated RMS error exceeds the "
        "uncompensated one";
  return out;
}

ContourMetrics contour_metrics(const std::vector<AxisResult>& axes) {
  const Eigen::Index samples = axes.front().desired.size();
  const Eigen::Index dims = static_cast<Eigen::Index>(axes.size());
  Eigen::MatrixXd path(samples, dims), compensated(samples, dims), uncompensated(samples, dims);
  for (Eigen::Index a = 0; a < dims; ++a) {
    path.col(a) = axes[a].desired;
    compensated.col(a) = axes[a].predicted_output;
    uncompensated.col(a) = axes[a].uncompensated_output;
  }
  const std::vector<Eigen::VectorXd> errors =
      contour_errors_batch(path, {&compensated, &uncompensated});
  const Eigen::VectorXd &e = errors[0], &eu = errors[1];
  return {rms(e), max_abs(e), rms(eu), max_abs(eu)};
}

/// Travel ranges: one for every axis or one per axis, finite, min < max; full look-ahead only
/// (the windows of limited look-ahead have no row for them).
void validate_travel(const DerivativeLimits& limits, const std::string& at,
                     const CompensationJob& job) {
  if (limits.position.empty()) return;
  if (limits.position.size() != 1 && limits.position.size() != job.axes.size())
    throw InvalidInput(at, "gives " + std::to_string(limits.position.size()) +
                               " ranges; give one for every axis or one per axis (" +
                               std::to_string(job.axes.size()) + ")");
  if (job.lookahead.mode != LookaheadMode::kFull)
    throw InvalidInput(at, "travel limits need full look-ahead (lookahead.mode \"full\")");
  for (std::size_t i = 0; i < limits.position.size(); ++i) {
    const TravelRange& range = limits.position[i];
    const std::string field = limits.position.size() == 1 ? at : indexed(at, i);
    if (range.min && !std::isfinite(*range.min))
      throw InvalidInput(field + ".min", "must be a finite number or null");
    if (range.max && !std::isfinite(*range.max))
      throw InvalidInput(field + ".max", "must be a finite number or null");
    if (range.min && range.max && !(*range.min < *range.max))
      throw InvalidInput(field, "min (" + std::to_string(*range.min) + ") must be below max (" +
                                    std::to_string(*range.max) + ")");
  }
}

void validate_objective(const CompensationJob& job) {
  const Objective& o = job.objective;
  if (!std::isfinite(o.max_error_weight) || o.max_error_weight < 0)
    throw InvalidInput("objective.max_error_weight", "must be a finite number >= 0");
  if (o.norm == ErrorNorm::kInf && o.max_error_weight > 0)
    throw InvalidInput("objective.max_error_weight",
                       "applies to norm 2 only (norm \"inf\" is the max error alone)");
  if (!o.uses_max_error()) return;
  const std::string field =
      o.norm == ErrorNorm::kInf ? "objective.norm" : "objective.max_error_weight";
  // Every sample's error is a row: a window cannot know the error it does not see.
  if (job.lookahead.mode != LookaheadMode::kFull)
    throw InvalidInput(field,
                       "the max-error objective needs full look-ahead (lookahead.mode "
                       "\"full\")");
  for (std::size_t i = 0; i < job.axes.size(); ++i)
    if (job.axes[i].learning)
      throw InvalidInput(field, "the max-error objective does not take a learning step (" +
                                    indexed("axes", i) + ".learning)");
  if (o.norm == ErrorNorm::kInf && highest_weighted_order(job) > 0)
    throw InvalidInput("tracking_weights",
                       "apply to the 2-norm objective; norm \"inf\" minimizes the position "
                       "error alone");
}

void validate_learning(const LearningStep& step, const CompensationJob& job, const Spline& spline,
                       const std::string& at) {
  if (job.lookahead.mode != LookaheadMode::kFull)
    throw InvalidInput("lookahead.mode", "iterative learning needs full look-ahead");
  const auto finite = [&](const Eigen::VectorXd& v, const std::string& field, Eigen::Index size) {
    if (v.size() != size)
      throw InvalidInput(at + "." + field, "has " + std::to_string(v.size()) +
                                               " values but the job needs " + std::to_string(size));
    for (Eigen::Index k = 0; k < v.size(); ++k)
      if (!std::isfinite(v(k)))
        throw InvalidInput(indexed(at + "." + field, k), "must be a finite number");
  };
  finite(step.previous_control_points, "previous_control_points", spline.control_points());
  finite(step.tracking_error, "tracking_error", total_samples(job));
  if (step.gain && !(std::isfinite(*step.gain) && *step.gain > 0 && *step.gain <= 1))
    throw InvalidInput(at + ".gain", "must be a number in (0, 1]");
  if (step.regularization && !(std::isfinite(*step.regularization) && *step.regularization >= 0))
    throw InvalidInput(at + ".regularization", "must be a finite number >= 0");
  if (!(std::isfinite(step.noise_rms) && step.noise_rms >= 0))
    throw InvalidInput(at + ".noise_rms", "must be a finite number >= 0");
}

}  // namespace

const char* to_string(SolverStatus s) {
  switch (s) {
    case SolverStatus::kOptimal:
      return "optimal";
    case SolverStatus::kInfeasible:
      return "infeasible";
    case SolverStatus::kMaxIterations:
      return "max_iterations";
    case SolverStatus::kIllConditioned:
      return "ill_conditioned";
    case SolverStatus::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

void validate(const CompensationJob& job) {
  if (job.spline.search) return detail::validate_spline_search(job);  // spline_search.cpp
  if (!std::isfinite(job.sample_time_s) || job.sample_time_s <= 0)
    throw InvalidInput("sample_time_s", "must be a finite number > 0 s");
  if (job.axes.empty()) throw InvalidInput("axes", "must list at least one axis");
  const Eigen::Index samples = job.axes.front().desired.size();
  for (std::size_t i = 0; i < job.axes.size(); ++i) {
    const AxisJob& axis = job.axes[i];
    const std::string at = indexed("axes", i);
    if (axis.desired.size() < 4)
      throw InvalidInput(at + ".desired",
                         "needs at least 4 samples, got " + std::to_string(axis.desired.size()));
    if (axis.desired.size() != samples)
      throw InvalidInput(at + ".desired", "has " + std::to_string(axis.desired.size()) +
                                              " samples but axes[0].desired has " +
                                              std::to_string(samples));
    for (Eigen::Index k = 0; k < axis.desired.size(); ++k)
      if (!std::isfinite(axis.desired(k)))
        throw InvalidInput(indexed(at + ".desired", k), "must be a finite number");
    if (detail::coupled_group_of(job, i) >= 0) continue;  // the group's plant serves it
    try {
      validate(axis.plant);
      discretize_zoh(to_state_space(axis.plant), job.sample_time_s);
    } catch (const InvalidInput& e) {
      throw e.at(at + ".plant.model");
    }
  }
  detail::validate_coupled(job);
  if (!std::isfinite(job.settle_s) || job.settle_s < 0)
    throw InvalidInput("settle_s", "must be a finite number >= 0 s");
  // The hold's sample count is an int (and a vector size): refuse what cannot be one.
  if (job.settle_s / job.sample_time_s > 1e9)
    throw InvalidInput("settle_s", "a hold of more than 10^9 samples cannot be solved");
  Spline spline;
  try {
    spline = spline_for_horizon(job);
  } catch (const InvalidInput& e) {
    throw e.at("spline");
  }
  const int max_ic = std::min(kMaxTrackedDerivative, spline.degree - 1);
  if (job.initial_derivatives < -1 || job.initial_derivatives > max_ic)
    throw InvalidInput("initial_conditions.derivatives",
                       "must be from -1 (none) to " + std::to_string(max_ic) +
                           " (at most degree - 1 and 3), got " +
                           std::to_string(job.initial_derivatives));
  const char* names[] = {"velocity", "acceleration", "jerk"};
  for (int r = 0; r < 3; ++r) {
    const double w = job.tracking_weights[r];
    if (!std::isfinite(w) || w < 0)
      throw InvalidInput(std::string("tracking_weights.") + names[r],
                         "must be a finite number >= 0 s^" + std::to_string(r + 1));
    validate_limit(job.limits.command.by_order[r], std::string("limits.command.") + names[r]);
    validate_limit(job.limits.output.by_order[r], std::string("limits.output.") + names[r]);
  }
  validate_travel(job.limits.command, "limits.command.position", job);
  validate_travel(job.limits.output, "limits.output.position", job);
  validate_objective(job);
  for (std::size_t i = 0; i < job.compare.size(); ++i) {
    const std::string& name = job.compare[i];
    const std::string at = indexed("compare", i);
    if (!detail::is_baseline_name(name))
      throw InvalidInput(at,
                         "unknown baseline '" + name + "'; allowed: " + detail::baseline_names());
    for (std::size_t j = 0; j < i; ++j)
      if (job.compare[j] == name)
        throw InvalidInput(
            at, "duplicate baseline '" + name + "' (also " + indexed("compare", j) + ")");
    if (name != "zpetc") continue;
    for (std::size_t a = 0; a < job.axes.size(); ++a) {
      try {  // ZPETC needs a stable plant with DC gain: refuse before solving, not after
        factor_for_zpetc(discretize_zoh(to_state_space(job.axes[a].plant), job.sample_time_s));
      } catch (const InvalidInput& e) {
        throw InvalidInput(at, "zpetc on axis '" + job.axes[a].name + "': " + e.problem());
      }
    }
  }
  for (std::size_t i = 0; i < job.axes.size(); ++i)
    if (job.axes[i].learning)
      validate_learning(*job.axes[i].learning, job, spline, indexed("axes", i) + ".learning");
  if (job.lookahead.mode == LookaheadMode::kLimited) {
    // A window must hold at least one whole column support, or no coefficient can be settled.
    long widest = 0;
    const double E = total_samples(job) - 1;
    for (std::size_t i = 0; i + spline.degree + 1 < spline.knots.size(); ++i)
      widest = std::max(widest, static_cast<long>(std::ceil(
                                    (spline.knots[i + spline.degree + 1] - spline.knots[i]) * E)));
    if (job.lookahead.window_samples < widest + 1)
      throw InvalidInput("lookahead.window_samples",
                         "must cover one basis function support (" + std::to_string(widest + 1) +
                             " samples with this spline), got " +
                             std::to_string(job.lookahead.window_samples));
    if (job.lookahead.commit_samples < 1 ||
        job.lookahead.commit_samples > job.lookahead.window_samples)
      throw InvalidInput("lookahead.commit_samples",
                         "must be from 1 to window_samples (" +
                             std::to_string(job.lookahead.window_samples) + "), got " +
                             std::to_string(job.lookahead.commit_samples));
  }
}

MemoryEstimate estimate_memory(const CompensationJob& job) {
  if (job.spline.search) {  // one candidate at a time: the widest is the peak
    MemoryEstimate widest = estimate_memory(detail::widest_spline_candidate(job));
    if (widest.field == "spline.control_points") widest.field = "spline.max_control_points";
    return widest;
  }
  // Per sample and axis, from quell_bench_full_lookahead at 10^6 samples (tests/bench/README.md:
  // 127 MB unconstrained, 239 MB with v/a limits, of which the sampled basis is 52 B per order)
  // plus the result as JSON (four series of 16 B parsed and ~24 B printed each).
  constexpr double kSolveBytesPerSample = 80;
  constexpr double kResultBytesPerSample = 160;
  const Spline spline = spline_for_horizon(job);
  const double samples = static_cast<double>(total_samples(job));
  const double axes = static_cast<double>(job.axes.size());
  const double basis = (sampled_derivatives(job) + 1) * samples * ((spline.degree + 1) * 8.0 + 4);
  const double per_axis = samples * (kSolveBytesPerSample + kResultBytesPerSample);
  // Dense normal equations below the stage-form crossover (and for learning steps): H, its
  // factor and a copy; the stage form is O(n) and counted in the per-sample figure.
  const double n = spline.control_points();
  const bool dense = n < detail::structured_min_control_points() ||
                     std::any_of(job.axes.begin(), job.axes.end(),
                                 [](const AxisJob& axis) { return axis.learning.has_value(); });
  const double normal = dense ? 3 * 8 * n * n : 0;
  // The max-error objective holds N~ dense (E x n), a transient dense N, one G N_r per output
  // derivative limit, and a working set (rows and their null-space images) that can grow to
  // every row: 2 (E + 1) per row family (the error and each limit; objective_inf.cpp).
  double max_error = 0;
  if (job.objective.uses_max_error()) {
    int output_limits = 0, families = 1;
    for (int r = 0; r < 3; ++r) {
      output_limits += job.limits.output.by_order[r] ? 1 : 0;
      families +=
          (job.limits.output.by_order[r] ? 1 : 0) + (job.limits.command.by_order[r] ? 1 : 0);
    }
    families += (job.limits.command.position.empty() ? 0 : 1) +
                (job.limits.output.position.empty() ? 0 : 1);
    max_error = 8.0 * samples * (n + 1) * (2 + output_limits + 4 * families) + 3 * 8 * n * n;
  }
  // Every axis has as many samples: the field is what makes them many.
  const double coupled = detail::coupled_memory_bytes(job, samples, n);
  MemoryEstimate estimate{basis + axes * per_axis + normal + max_error + coupled,
                          "axes[0].desired"};
  if (coupled > basis + axes * per_axis + normal + max_error) {
    estimate.field = "coupled";
  } else if (normal + max_error > basis + axes * per_axis) {
    estimate.field = "spline.control_points";
  } else if (settle_samples(job) > job.axes.front().desired.size()) {
    estimate.field = "settle_s";
  }
  return estimate;
}

CompensationResult compensate(const CompensationJob& job, const ProgressCallback& progress) {
  if (job.spline.search) return detail::compensate_with_spline_search(job, progress);
  return detail::compensate_axes(job, progress, /*with_contour=*/true);
}

CompensationResult detail::compensate_axes(const CompensationJob& job,
                                           const ProgressCallback& progress, bool with_contour) {
  validate(job);
  const auto t0 = std::chrono::steady_clock::now();
  CompensationResult out;
  out.sample_time_s = job.sample_time_s;
  const Spline spline = spline_for_horizon(job);
  const int samples = static_cast<int>(job.axes.front().desired.size()) + settle_samples(job);
  // One basis for all axes: they share the spline and the time grid.
  const SampledBasis basis =
      sample_basis(spline, samples, job.sample_time_s, sampled_derivatives(job));
  out.solver.condition_estimate = 1.0;
  const double axes = static_cast<double>(job.axes.size());
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const AxisJob& axis = job.axes[a];
    // Progress within an axis comes from the windows of a limited look-ahead solve.
    const auto axis_progress = [&](double f) { return !progress || progress((a + f) / axes); };
    if (!axis_progress(0.0)) {
      out.solver.status = SolverStatus::kCancelled;
      out.solver.message = "cancelled";
      out.axes.clear();
      break;
    }
    if (detail::coupled_group_of(job, a) >= 0) {  // solved with its group below
      out.axes.emplace_back();
      continue;
    }
    const LinearSystem plant = discretize_zoh(to_state_space(axis.plant), job.sample_time_s);
    AxisSolve s = solve_axis(job, axis, a, spline, basis, plant, axis_progress);
    out.solver.condition_estimate = std::min(out.solver.condition_estimate, s.rcond);
    out.solver.iterations += s.iterations;
    if (s.status != SolverStatus::kOptimal) {
      out.solver.status = s.status;
      out.solver.message = "axis '" + axis.name + "': " + s.message;
      out.axes.clear();
      break;
    }
    if (!s.message.empty())
      out.solver.message +=
          (out.solver.message.empty() ? "" : "; ") + ("axis '" + axis.name + "': " + s.message);
    s.result.non_minimum_phase_zeros = analyze(to_state_space(axis.plant)).non_minimum_phase_zeros;
    out.axes.push_back(std::move(s.result));
  }
  for (std::size_t g = 0; g < job.coupled.size() && out.succeeded(); ++g) {
    if (progress && !progress(0.9 * g / job.coupled.size())) {
      out.solver.status = SolverStatus::kCancelled;
      out.solver.message = "cancelled";
      out.axes.clear();
      break;
    }
    std::vector<Eigen::VectorXd> desired, initial;
    std::vector<std::size_t> index;
    for (const std::string& name : job.coupled[g].axes)
      for (std::size_t a = 0; a < job.axes.size(); ++a)
        if (job.axes[a].name == name) {
          index.push_back(a);
          desired.push_back(extended_desired(job.axes[a], settle_samples(job)));
          initial.push_back(desired_initial_derivatives(desired.back(), job.sample_time_s,
                                                        job.initial_derivatives));
        }
    const double groups = static_cast<double>(job.coupled.size());
    detail::CoupledSolve s =
        detail::solve_coupled_group(job, g, spline, basis, desired, initial, [&](double f) {
          return !progress || progress(0.9 * (static_cast<double>(g) + f) / groups);
        });
    out.solver.condition_estimate = std::min(out.solver.condition_estimate, s.rcond);
    out.solver.iterations += s.iterations;
    if (s.status != SolverStatus::kOptimal) {
      out.solver.status = s.status;
      out.solver.message = "coupled[" + std::to_string(g) + "]: " + s.message;
      out.axes.clear();
      out.coupled.clear();
      break;
    }
    for (std::size_t k = 0; k < index.size(); ++k) out.axes[index[k]] = std::move(s.axes[k]);
    out.coupled.push_back(std::move(s.group));
  }
  // solve_ms is the solver's time; the contour metric (a nearest-point search) comes after.
  out.solver.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (out.succeeded() && progress && !progress(0.99)) {
    out.solver.status = SolverStatus::kCancelled;
    out.solver.message = "cancelled";
    out.axes.clear();
  }
  if (out.succeeded() && !job.compare.empty()) {
    for (std::size_t a = 0; a < job.axes.size(); ++a) {
      const LinearSystem continuous = to_state_space(job.axes[a].plant);
      AxisResult& r = out.axes[a];
      r.baselines = detail::evaluate_baselines(job.compare, continuous,
                                               discretize_zoh(continuous, job.sample_time_s),
                                               r.desired, job.sample_time_s);
    }
  }
  if (with_contour && out.succeeded() && out.axes.size() >= 2)
    out.contour = contour_metrics(out.axes);
  if (out.succeeded() && progress) progress(1.0);
  return out;
}

Spline detail::job_spline(const CompensationJob& job) {
  return spline_for_horizon(job);
}

}  // namespace quell
