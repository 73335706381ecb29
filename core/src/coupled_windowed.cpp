// Limited look-ahead for a coupled group (claims 2 and 11): the SISO windows (window_plan.hpp)
// with a joint sub-problem. Window [k0, k1) frees columns [c0, c1) of every axis, m nf unknowns
// stacked by axis; output i over the window is
//   y_i = C_i A^(k - k0) x(k0) + (response to the committed columns' command on [k0, k1))
//       + sum_j F_ij p'_j,free
// with x(k0) the MIMO state the committed commands left (one per tracked derivative order),
// carried exactly from window to window. The window's matrices are dense and built per window:
// groups are a few axes and a window a few hundred samples (no layout cache as on one axis).
#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "coupled_joint.hpp"
#include "quell/least_squares.hpp"
#include "quell/lookahead.hpp"
#include "window_plan.hpp"

namespace quell::detail {
namespace {

/// One filtered signal: order r of every command through the plant.
struct Signal {
  int order = 0;
  double weight = 0;  ///< tracking weight (1 for position; 0: limits only)
  std::optional<double> output_limit;
  Eigen::VectorXd state;  ///< x(k0) left by the committed columns' order-r command
};

/// Order r of every committed command (columns before `committed`) on [k0, k1): len x m.
Eigen::MatrixXd committed_command(const BandedMatrix& N, const Eigen::MatrixXd& P, long committed,
                                  long k0, long k1) {
  Eigen::MatrixXd U = Eigen::MatrixXd::Zero(k1 - k0, P.cols());
  for (long k = k0; k < k1; ++k) {
    const long first = N.first_col[k], last = std::min<long>(first + N.width, committed);
    for (long c = first; c < last; ++c) U.row(k - k0) += N.values(k, c - first) * P.row(c);
  }
  return U;
}

/// Outputs on [k0, k0 + U.rows()) from state x driven by U (rows x inputs); x is advanced.
Eigen::MatrixXd respond(const MimoSystem& sys, Eigen::VectorXd& x, const Eigen::MatrixXd& U) {
  Eigen::MatrixXd Y(U.rows(), sys.outputs());
  for (Eigen::Index k = 0; k < U.rows(); ++k) {
    Y.row(k).noalias() = (sys.C * x + sys.D * U.row(k).transpose()).transpose();
    x = (sys.A * x + sys.B * U.row(k).transpose()).eval();
  }
  return Y;
}

/// F[i] (len x m nf): output i's response from rest at k0 to each free column of each input.
std::vector<Eigen::MatrixXd> free_response(const MimoSystem& sys, const BandedMatrix& N, long k0,
                                           long k1, long c0, long c1) {
  const long len = k1 - k0, nf = c1 - c0;
  const int m = sys.inputs();
  std::vector<Eigen::MatrixXd> F(sys.outputs(), Eigen::MatrixXd::Zero(len, m * nf));
  Eigen::MatrixXd S(sys.order(), nf), next(sys.order(), nf);
  Eigen::RowVectorXd u(nf);
  for (int j = 0; j < m; ++j) {
    S.setZero();
    for (long k = k0; k < k1; ++k) {
      u.setZero();
      const long first = N.first_col[k];
      for (long c = std::max(first, c0); c < std::min<long>(first + N.width, c1); ++c)
        u(c - c0) = N.values(k, c - first);
      for (int i = 0; i < sys.outputs(); ++i)
        F[i].block(k - k0, j * nf, 1, nf).noalias() = sys.C.row(i) * S + sys.D(i, j) * u;
      next.noalias() = sys.A * S + sys.B.col(j) * u;
      S.swap(next);
    }
  }
  return F;
}

/// The initial conditions' rows that still bind a free column of the window, on the free
/// columns, less what the committed columns already give (nothing after the first samples).
EqualityConstraints window_equalities(const EqualityConstraints& eq, const Eigen::MatrixXd& P,
                                      long committed, long c1) {
  const long n = P.rows(), nf = c1 - committed;
  const int m = static_cast<int>(P.cols());
  std::vector<Eigen::Index> keep;
  Eigen::MatrixXd Q(eq.Q.rows(), m * nf);
  Eigen::VectorXd z = eq.z;
  for (int j = 0; j < m; ++j) {
    Q.middleCols(j * nf, nf) = eq.Q.middleCols(j * n + committed, nf);
    z -= eq.Q.middleCols(j * n, committed) * P.col(j).head(committed);
  }
  for (Eigen::Index r = 0; r < Q.rows(); ++r)
    if (Q.row(r).cwiseAbs().maxCoeff() > 0) keep.push_back(r);
  const auto rows = static_cast<Eigen::Index>(keep.size());
  EqualityConstraints out{Eigen::MatrixXd(rows, m * nf), Eigen::VectorXd(rows)};
  for (Eigen::Index r = 0; r < rows; ++r) {
    out.Q.row(r) = Q.row(keep[r]);
    out.z(r) = z(keep[r]);
  }
  return out;
}

/// The channels G_jj side by side, block-diagonal: per-axis FBS, its past included.
MimoSystem diagonal_channels(const MimoSystem& sys) {
  const int m = sys.inputs(), nx = sys.order();
  MimoSystem d{Eigen::MatrixXd::Zero(m * nx, m * nx), Eigen::MatrixXd::Zero(m * nx, m),
               Eigen::MatrixXd::Zero(m, m * nx), Eigen::MatrixXd::Zero(m, m), sys.sample_time_s};
  for (int j = 0; j < m; ++j) {
    d.A.block(j * nx, j * nx, nx, nx) = sys.A;
    d.B.block(j * nx, j, nx, 1) = sys.B.col(j);
    d.C.block(j, j * nx, 1, nx) = sys.C.row(j);
    d.D(j, j) = sys.D(j, j);
  }
  return d;
}

std::vector<Signal> signals_of(const CompensationJob& job, int states) {
  std::vector<Signal> signals{{0, 1.0, std::nullopt, Eigen::VectorXd::Zero(states)}};
  for (int r = 1; r <= kJointMaxOrder; ++r) {
    const double w = job.tracking_weights[r - 1];
    const auto& limit = job.limits.output.by_order[r - 1];
    if (w > 0 || limit) signals.push_back({r, w, limit, Eigen::VectorXd::Zero(states)});
  }
  return signals;
}

}  // namespace

JointSolution solve_joint_windowed(const CompensationJob& job, const MimoSystem& plant,
                                   bool diagonal_only, const std::vector<std::string>& names,
                                   const Spline& spline, const SampledBasis& basis,
                                   const std::vector<Eigen::VectorXd>& targets0,
                                   const std::vector<std::vector<Eigen::VectorXd>>& derivatives,
                                   const EqualityConstraints& eq,
                                   const std::function<bool(double)>& progress) {
  const MimoSystem sys = diagonal_only ? diagonal_channels(plant) : plant;
  const int m = sys.inputs();
  const long n = basis.N(0).cols, R = basis.N(0).rows();
  const double ts = job.sample_time_s;
  const SampledColumns columns(basis, spline);
  const WindowSettings settings{job.lookahead.window_samples, job.lookahead.commit_samples};
  std::vector<Signal> signals = signals_of(job, sys.order());
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(n, m);  // column j: p'_j
  JointSolution out;
  out.rcond = 1.0;
  long k0 = 0, committed = 0;
  while (committed < n) {
    if (progress && !progress(static_cast<double>(k0) / static_cast<double>(R))) {
      out.status = SolverStatus::kCancelled;
      out.message = "cancelled";
      return out;
    }
    const WindowPlan plan = plan_window(columns, n, R, 0, settings, k0, committed);
    const long k1 = plan.k1, c1 = plan.c1, len = k1 - k0, nf = c1 - committed;
    const Eigen::Index unknowns = static_cast<Eigen::Index>(m) * nf;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(unknowns, unknowns);
    Eigen::VectorXd b = Eigen::VectorXd::Zero(unknowns);
    std::vector<JointLimits::Block> blocks;
    for (Signal& s : signals) {
      const BandedMatrix& N = basis.N(s.order);
      Eigen::VectorXd x = s.state;  // the window's past through every output
      const Eigen::MatrixXd past = respond(sys, x, committed_command(N, P, committed, k0, k1));
      const std::vector<Eigen::MatrixXd> F = free_response(sys, N, k0, k1, committed, c1);
      const double w2 = s.weight * s.weight;
      for (int i = 0; i < m && w2 > 0; ++i) {
        const Eigen::VectorXd& target = s.order == 0 ? targets0[i] : derivatives[i][s.order - 1];
        H.selfadjointView<Eigen::Lower>().rankUpdate(F[i].transpose(), w2);
        b.noalias() += w2 * F[i].transpose() * (target.segment(k0, len) - past.col(i));
      }
      if (s.output_limit)
        for (int i = 0; i < m; ++i)
          blocks.push_back({F[i], nullptr, 0, *s.output_limit,
                            std::string("limits.output.") + kJointOrderNames[s.order - 1] +
                                " on axis '" + names[i] + "'",
                            past.col(i)});
    }
    H.triangularView<Eigen::StrictlyUpper>() = H.transpose();
    for (int r = 1; r <= kJointMaxOrder; ++r) {
      const auto& limit = job.limits.command.by_order[r - 1];
      if (!limit) continue;
      const BandedMatrix& N = basis.N(r);
      const Eigen::MatrixXd known = committed_command(N, P, committed, k0, k1);
      for (int j = 0; j < m; ++j) {
        JointLimits::Block block{Eigen::MatrixXd::Zero(len, unknowns),
                                 nullptr,
                                 0,
                                 *limit,
                                 std::string("limits.command.") + kJointOrderNames[r - 1] +
                                     " on axis '" + names[j] + "'",
                                 known.col(j)};
        for (long k = k0; k < k1; ++k) {
          const long first = N.first_col[k];
          for (long c = std::max(first, committed); c < std::min<long>(first + N.width, c1); ++c)
            block.R(k - k0, j * nf + c - committed) = N.values(k, c - first);
        }
        blocks.push_back(std::move(block));
      }
    }
    const EqualityConstraints eqw = window_equalities(eq, P, committed, c1);
    const ScaledCholesky factor(H);
    out.rcond = std::min(out.rcond, factor.rcond);
    const std::string at = "window at sample " + std::to_string(k0) + ": ";
    if (!factor.ok) {
      out.status = SolverStatus::kIllConditioned;
      out.message = at +
                    "the joint filtered basis is numerically rank deficient (reciprocal "
                    "condition " +
                    std::to_string(factor.rcond) +
                    "); use a longer window_samples or fewer "
                    "control points";
      return out;
    }
    JointSolution window;
    if (blocks.empty()) {
      const LeastSquaresSolution sol = solve_equality_constrained(factor, b, eqw);
      window.status = sol.ok ? SolverStatus::kOptimal : SolverStatus::kIllConditioned;
      if (!sol.ok)
        window.message =
            "the joint filtered basis under the initial conditions is numerically "
            "rank deficient; use a longer window_samples or fewer control points";
      window.P = sol.p;
    } else {
      JointLimits limits(std::move(blocks), unknowns, ts, k0);
      const double done = static_cast<double>(k0) / static_cast<double>(R);
      const QpResult qp = solve_qp(factor, b, eqw, limits,
                                   {.keep_going = [&] { return !progress || progress(done); }});
      take_qp_result(qp, limits, window);
    }
    out.iterations += window.iterations + 1;
    ++out.windows;
    if (window.status != SolverStatus::kOptimal) {
      out.status = window.status;
      out.message = window.status == SolverStatus::kCancelled ? "cancelled" : at + window.message;
      return out;
    }
    for (int j = 0; j < m; ++j) P.col(j).segment(committed, nf) = window.P.segment(j * nf, nf);
    // Carry every state to the next window's start: the command on [k0, k0_next) is the
    // columns committed now (later ones start at k0_next or after).
    if (plan.next < n)
      for (Signal& s : signals)
        respond(sys, s.state, committed_command(basis.N(s.order), P, plan.next, k0, plan.k0_next));
    committed = plan.next;
    k0 = plan.k0_next;
  }
  out.P.resize(static_cast<Eigen::Index>(m) * n);
  for (int j = 0; j < m; ++j) out.P.segment(j * n, n) = P.col(j);
  out.status = SolverStatus::kOptimal;
  return out;
}

double windowed_joint_memory_bytes(const CompensationJob& job, double m, double samples, double n) {
  const double len = std::min<double>(samples, job.lookahead.window_samples);
  // Free columns: the window's share of the spline plus the supports reaching into it.
  const double nf = std::min(n, n * len / std::max(1.0, samples) + job.spline.degree + 2);
  double limited = 0;  // dense rows of every command and output limit
  for (int r = 0; r < kJointMaxOrder; ++r)
    limited += (job.limits.command.by_order[r] ? m : 0) + (job.limits.output.by_order[r] ? m : 0);
  const double signals = 1 + kJointMaxOrder;
  const double filtered = signals * m * len * m * nf * 8;  // F per signal and output
  return filtered + limited * len * m * nf * 8 + 3 * 8 * (m * nf) * (m * nf) + n * m * 8;
}

}  // namespace quell::detail
