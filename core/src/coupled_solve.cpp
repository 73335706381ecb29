// Claim 11: all axes of a coupled group in one least squares / QP. The unknowns are stacked,
// P = [p'_1; ...; p'_m], and output i sees sum_j G_ij N p'_j: the filtered basis of every input
// through every output. The normal matrix is dense over all axes, (m n)^2: groups are a few
// axes; long jobs pay O((m n)^3) for its factor (no stage form yet).
#include "coupled_solve.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>

#include "coupled_joint.hpp"
#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/least_squares.hpp"
#include "quell/metrics.hpp"
#include "quell/qp.hpp"

namespace quell::detail {
namespace {

constexpr int kMaxOrder = kJointMaxOrder;
const auto& kOrderNames = kJointOrderNames;

/// F[i].col(c): output i's response, from rest, to column c of N on input `input`.
std::vector<Eigen::MatrixXd> filtered_columns(const MimoSystem& sys, int input,
                                              const BandedMatrix& N) {
  const int p = sys.outputs(), n = N.cols, E = N.rows();
  std::vector<Eigen::MatrixXd> F(p, Eigen::MatrixXd(E, n));
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(sys.order(), n), next(sys.order(), n);
  Eigen::RowVectorXd u = Eigen::RowVectorXd::Zero(n);
  for (int k = 0; k < E; ++k) {
    u.setZero();
    u.segment(N.first_col[k], N.width) = N.values.row(k);
    for (int i = 0; i < p; ++i) F[i].row(k).noalias() = sys.C.row(i) * S + sys.D(i, input) * u;
    next.noalias() = sys.A * S + sys.B.col(input) * u;
    S.swap(next);
  }
  return F;
}

/// (G_ij N)^T (G_ik N) column by column: column d through G_ik, then the adjoint pass of
/// G_ij (O(n E nx^2) time, O(E) memory; no dense G N).
Eigen::MatrixXd cross_gram(const LinearSystem& gij, const LinearSystem& gik,
                           const BandedMatrix& N) {
  Eigen::MatrixXd X(N.cols, N.cols);
  Eigen::VectorXd unit = Eigen::VectorXd::Zero(N.cols);
  for (int d = 0; d < N.cols; ++d) {
    unit(d) = 1;
    X.col(d) = filtered_transpose_times(gij, N, simulate(gik, N * unit));
    unit(d) = 0;
  }
  return X;
}

/// One joint solve on `sys`; `diagonal_only` keeps the channels G_jj alone (per-axis FBS).
/// H_jk = sum_i (G_ij N)^T (G_ik N): the diagonal blocks by the filtered Gramian (gram.cpp),
/// the others by cross_gram; only output limits need the dense G N rows.
JointSolution solve_joint(const CompensationJob& job, const MimoSystem& sys, bool diagonal_only,
                          const std::vector<std::string>& names, const SampledBasis& basis,
                          const std::vector<Eigen::VectorXd>& targets0,
                          const std::vector<std::vector<Eigen::VectorXd>>& derivative_targets,
                          const EqualityConstraints& eq) {
  const int m = sys.inputs(), n = basis.N(0).cols;
  const double ts = job.sample_time_s;
  NormalEquations ne;
  ne.H = Eigen::MatrixXd::Zero(m * n, m * n);
  ne.b = Eigen::VectorXd::Zero(m * n);
  std::vector<JointLimits::Block> blocks;
  for (int order = 0; order <= kMaxOrder; ++order) {
    const double w = order == 0 ? 1.0 : job.tracking_weights[order - 1];
    if (order > 0 && job.limits.command.by_order[order - 1])
      for (int j = 0; j < m; ++j)
        blocks.push_back({{},
                          &basis.N(order),
                          static_cast<Eigen::Index>(j) * n,
                          *job.limits.command.by_order[order - 1],
                          std::string("limits.command.") + kOrderNames[order - 1] + " on axis '" +
                              names[j] + "'"});
    if (w > 0) {
      const BandedMatrix& N = basis.N(order);
      const double w2 = w * w;
      for (int i = 0; i < sys.outputs(); ++i) {
        const Eigen::VectorXd& t = order == 0 ? targets0[i] : derivative_targets[i][order - 1];
        for (int j = 0; j < m; ++j) {
          if (diagonal_only && j != i) continue;
          const LinearSystem g = channel(sys, i, j);
          ne.b.segment(j * n, n) += w2 * filtered_transpose_times(g, N, t);
          ne.H.block(j * n, j * n, n, n) += w2 * filtered_gram(g, N);
          if (diagonal_only) continue;
          for (int k = j + 1; k < m; ++k)
            ne.H.block(j * n, k * n, n, n) += w2 * cross_gram(g, channel(sys, i, k), N);
        }
      }
    }
    if (order > 0 && job.limits.output.by_order[order - 1]) {
      std::vector<std::vector<Eigen::MatrixXd>> F;  // F[j][i]: output i through input j
      for (int j = 0; j < m; ++j) F.push_back(filtered_columns(sys, j, basis.N(order)));
      for (int i = 0; i < sys.outputs(); ++i) {
        JointLimits::Block block{
            Eigen::MatrixXd::Zero(basis.N(order).rows(), m * n), nullptr, 0,
            *job.limits.output.by_order[order - 1],
            std::string("limits.output.") + kOrderNames[order - 1] + " on axis '" + names[i] + "'"};
        for (int j = 0; j < m; ++j)
          if (!diagonal_only || j == i) block.R.middleCols(j * n, n) = F[j][i];
        blocks.push_back(std::move(block));
      }
    }
  }
  ne.H.triangularView<Eigen::StrictlyLower>() = ne.H.transpose();
  JointSolution out;
  const ScaledCholesky factor(ne.H);
  out.rcond = factor.rcond;
  if (!factor.ok) {
    out.message =
        "the joint filtered basis is numerically rank deficient (reciprocal "
        "condition " +
        std::to_string(factor.rcond) + "); use fewer control points or a wider knot spacing";
    return out;
  }
  if (blocks.empty()) {
    const LeastSquaresSolution sol = solve_equality_constrained(factor, ne.b, eq);
    out.P = sol.p;
    out.iterations = 1;
    out.status = SolverStatus::kOptimal;
    return out;
  }
  // The initial conditions fix each command's first derivatives: a command limit below them
  // can never be met (the per-axis solve says the same).
  const int c = job.initial_derivatives + 1;
  for (int j = 0; j < m; ++j)
    for (int order = 1; order < c; ++order) {
      const auto& limit = job.limits.command.by_order[order - 1];
      const double at0 = std::abs(eq.z(j * c + order));
      if (limit && at0 > *limit) {
        char buf[256];
        std::snprintf(buf, sizeof buf,
                      "limits.command.%s (%g) is below the initial %s %g of axis '%s' that the "
                      "initial conditions require at t = 0 s",
                      kOrderNames[order - 1], *limit, kOrderNames[order - 1], at0,
                      names[j].c_str());
        out.status = SolverStatus::kInfeasible;
        out.message = buf;
        return out;
      }
    }
  JointLimits limits(std::move(blocks), static_cast<Eigen::Index>(m) * n, ts);
  take_qp_result(solve_qp(factor, ne.b, eq, limits), limits, out);
  return out;
}

/// Commands N p'_j (deviation from rest) as columns.
Eigen::MatrixXd commands(const SampledBasis& basis, const Eigen::VectorXd& P, int m) {
  const int n = basis.N(0).cols;
  Eigen::MatrixXd U(basis.N(0).rows(), m);
  for (int j = 0; j < m; ++j) U.col(j) = basis.N(0) * Eigen::VectorXd(P.segment(j * n, n));
  return U;
}

}  // namespace

int coupled_group_of(const CompensationJob& job, std::size_t axis) {
  for (std::size_t g = 0; g < job.coupled.size(); ++g)
    for (const std::string& name : job.coupled[g].axes)
      if (name == job.axes[axis].name) return static_cast<int>(g);
  return -1;
}

void validate_coupled(const CompensationJob& job) {
  std::vector<std::string> seen_in(job.axes.size());
  for (std::size_t g = 0; g < job.coupled.size(); ++g) {
    const CoupledGroup& group = job.coupled[g];
    const std::string at = indexed("coupled", g);
    if (group.axes.size() < 2)
      throw InvalidInput(at + ".axes",
                         "must name at least 2 axes, got " + std::to_string(group.axes.size()));
    for (std::size_t k = 0; k < group.axes.size(); ++k) {
      const std::string field = indexed(at + ".axes", k);
      const auto it = std::find_if(job.axes.begin(), job.axes.end(),
                                   [&](const AxisJob& a) { return a.name == group.axes[k]; });
      if (it == job.axes.end()) {
        std::string names;
        for (const AxisJob& a : job.axes) names += (names.empty() ? "'" : ", '") + a.name + "'";
        throw InvalidInput(field,
                           "unknown axis '" + group.axes[k] + "'; the job's axes are " + names);
      }
      const auto i = static_cast<std::size_t>(it - job.axes.begin());
      if (!seen_in[i].empty())
        throw InvalidInput(field, "axis '" + group.axes[k] + "' is already in " + seen_in[i]);
      seen_in[i] = field;
      if (it->learning)
        throw InvalidInput(indexed("axes", i) + ".learning",
                           "iterative learning is not available on a coupled axis ('" + it->name +
                               "' is in " + at + ")");
    }
    try {
      validate(group.plant, static_cast<int>(group.axes.size()));
      discretize_zoh(to_state_space(group.plant), job.sample_time_s);
    } catch (const InvalidInput& e) {
      throw e.at(at + ".plant.model");
    }
  }
  if (job.coupled.empty()) return;
  if (!job.compare.empty())
    throw InvalidInput("compare",
                       "baselines are not evaluated on coupled axes; the result's "
                       "coupled[].per_axis_fbs compares per-axis FBS instead");
  // The joint solve is the 2-norm QP with derivative limits (claims 9 and 4 came in parallel).
  if (job.objective.uses_max_error())
    throw InvalidInput(
        job.objective.norm == ErrorNorm::kInf ? "objective.norm" : "objective.max_error_weight",
        "the max-error objective is not available with coupled axes yet");
  if (!job.limits.command.position.empty())
    throw InvalidInput("limits.command.position",
                       "travel limits are not available with coupled axes yet");
  if (!job.limits.output.position.empty())
    throw InvalidInput("limits.output.position",
                       "travel limits are not available with coupled axes yet");
}

CoupledSolve solve_coupled_group(const CompensationJob& job, std::size_t g, const Spline& spline,
                                 const SampledBasis& basis,
                                 const std::vector<Eigen::VectorXd>& desired,
                                 const std::vector<Eigen::VectorXd>& initial,
                                 const std::function<bool(double)>& progress) {
  const CoupledGroup& group = job.coupled[g];
  const int m = static_cast<int>(group.axes.size()), n = spline.control_points();
  const double ts = job.sample_time_s;
  const MimoSystem continuous = to_state_space(group.plant);
  const MimoSystem sys = discretize_zoh(continuous, ts);

  // Deviation form as on one axis: each rests at u0_j = x_d,j(0), y = u0 + G (u - u0).
  std::vector<double> u0(m);
  std::vector<Eigen::VectorXd> targets0(m);
  std::vector<std::vector<Eigen::VectorXd>> derivative_targets(m);
  for (int i = 0; i < m; ++i) {
    u0[i] = desired[i](0);
    targets0[i] = desired[i].array() - u0[i];
    Eigen::VectorXd d = desired[i];
    for (int order = 1; order <= kMaxOrder; ++order) {
      d = gradient(d, ts);
      derivative_targets[i].push_back(d);
    }
  }
  // Eq. 11 on each command: rows of N_0..N_(c-1) at t = 0 in that axis' block.
  const int c = job.initial_derivatives + 1;
  EqualityConstraints eq{Eigen::MatrixXd::Zero(c * m, m * n), Eigen::VectorXd::Zero(c * m)};
  if (c > 0) {
    const BasisPoint start = evaluate_basis(spline, 0.0, c - 1);
    for (int j = 0; j < m; ++j) {
      double time_scale = 1;
      for (int order = 0; order < c; ++order, time_scale /= basis.duration_s)
        eq.Q.row(j * c + order).segment(j * n + start.first, spline.degree + 1) =
            start.ders.row(order) * time_scale;
      eq.z.segment(j * c, c) = initial[j];
      eq.z(j * c) -= u0[j];
    }
  }

  // Full look-ahead: one joint solve; limited: its windows, progress reported between them
  // (the joint solve the first half, the per-axis comparison the second).
  const auto solve = [&](bool diagonal_only) {
    if (job.lookahead.mode == LookaheadMode::kFull)
      return solve_joint(job, sys, diagonal_only, group.axes, basis, targets0, derivative_targets,
                         eq);
    const double from = diagonal_only ? 0.5 : 0.0;
    return solve_joint_windowed(job, sys, diagonal_only, group.axes, spline, basis, targets0,
                                derivative_targets, eq,
                                [&](double f) { return !progress || progress(from + 0.5 * f); });
  };
  CoupledSolve out;
  out.group.axes = group.axes;
  out.group.lookahead = job.lookahead;
  const JointSolution joint = solve(false);
  out.group.windows = joint.windows;
  out.status = joint.status;
  out.message = joint.message;
  out.rcond = joint.rcond;
  out.iterations = joint.iterations;
  if (joint.status != SolverStatus::kOptimal) return out;

  const Eigen::MatrixXd U = commands(basis, joint.P, m);
  const Eigen::MatrixXd Y = simulate(sys, U);
  Eigen::MatrixXd D(U.rows(), m);
  for (int j = 0; j < m; ++j) D.col(j) = targets0[j];
  const Eigen::MatrixXd Yu = simulate(sys, D);
  for (int i = 0; i < m; ++i) {
    AxisResult r;
    r.name = group.axes[i];
    r.desired = desired[i];
    r.control_points = joint.P.segment(i * n, n).array() + u0[i];
    r.command = U.col(i).array() + u0[i];
    r.predicted_output = Y.col(i).array() + u0[i];
    r.uncompensated_output = Yu.col(i).array() + u0[i];
    r.non_minimum_phase_zeros = analyze(channel(continuous, i, i)).non_minimum_phase_zeros;
    AxisMetrics& mt = r.metrics;
    mt.rms_error = rms(r.desired - r.predicted_output);
    mt.max_error = max_abs(r.desired - r.predicted_output);
    mt.uncompensated_rms_error = rms(r.desired - r.uncompensated_output);
    mt.uncompensated_max_error = max_abs(r.desired - r.uncompensated_output);
    const std::vector<double> peaks = command_derivative_peaks(
        spline, r.control_points, static_cast<int>(r.command.size()), ts, kMaxOrder);
    mt.command_peak = {peaks[0], peaks[1], peaks[2]};
    mt.uncompensated_command_peak = finite_difference_peaks(r.desired, ts);
    out.axes.push_back(std::move(r));
  }
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      if (i == j) continue;
      CouplingTerm t{group.axes[i], group.axes[j], 0, 0,
                     simulate(channel(sys, i, j), Eigen::VectorXd(U.col(j)))};
      t.rms = rms(t.series);
      t.peak = max_abs(t.series);
      out.group.cross_coupling.push_back(std::move(t));
    }
  // Per-axis FBS for comparison: each axis solved on G_jj alone, then run on the coupled plant.
  const JointSolution separate = solve(true);
  if (separate.status == SolverStatus::kCancelled) {
    out.status = SolverStatus::kCancelled;
    out.message = separate.message;
    return out;
  }
  if (separate.status == SolverStatus::kOptimal) {
    const Eigen::MatrixXd Ys = simulate(sys, commands(basis, separate.P, m));
    for (int i = 0; i < m; ++i) {
      const Eigen::VectorXd e = targets0[i] - Ys.col(i);
      out.group.per_axis_fbs.push_back({group.axes[i], rms(e), max_abs(e)});
    }
  } else {
    out.group.per_axis_fbs_message = "per-axis FBS: " + separate.message;
  }
  const double scale = 1.0 + D.cwiseAbs().maxCoeff();  // D: every axis' desired deviation
  for (const AxisResult& r : out.axes)
    if (!r.command.allFinite() || !r.predicted_output.allFinite() ||
        max_abs(r.command - r.desired) > 1e3 * scale) {
      out.status = SolverStatus::kIllConditioned;
      out.message = "the joint solution diverged on axis '" + r.name +
                    "'; use fewer control points or a wider knot spacing";
    }
  return out;
}

double coupled_memory_bytes(const CompensationJob& job, double samples, double n) {
  double peak = 0;
  for (const CoupledGroup& group : job.coupled) {
    const double m = static_cast<double>(group.axes.size());
    double output_limits = 0;  // orders with an output limit: dense G N and its limit rows
    for (int r = 0; r < kMaxOrder; ++r) output_limits += job.limits.output.by_order[r] ? 1 : 0;
    const double dense_rows = output_limits > 0 ? 2 * m * m * samples * n * 8 : 0;
    const double normal = 3 * 8 * (m * n) * (m * n);  // H, its factor, the polarization terms
    const double series = m * (m - 1) * samples * (8 + 24) + 4 * m * samples * 8;
    const double solve = job.lookahead.mode == LookaheadMode::kLimited
                             ? windowed_joint_memory_bytes(job, m, samples, n)
                             : output_limits * dense_rows + normal;
    peak = std::max(peak, solve + series);
  }
  return peak;
}

}  // namespace quell::detail
