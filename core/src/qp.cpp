// Goldfarb-Idnani dual active-set method. Starts from the unconstrained minimum (or from a
// guessed active set), adds the most violated constraint at each major step and keeps the
// multipliers dual feasible, so that the first primal feasible point is optimal. H* and N* of
// the paper are applied through a Cholesky factor of H and V = H^-1 N for the active set N,
// with the Cholesky factor of the small Schur complement S = N^T V updated as rows are added
// (one new row) and dropped (a rank-one update), so a step costs O(n q), not a refactoring.
// All storage lives in QpWorkspace and is reused.
#include "quell/qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quell {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

void QpWorkspace::reserve(Eigen::Index n) {
  if (N_.rows() == n) return;
  for (Eigen::VectorXd* v : {&x_, &x0_, &z_, &z0_, &a_, &p_}) v->resize(n);
  N_.resize(n, 0);
  V_.resize(n, 0);
  L_.resize(0, 0);
  reserve_rows(std::min<Eigen::Index>(n, 64));
}

/// Room for q active rows (at most n), keeping the rows already there; grows geometrically, so
/// a workspace reused for QPs of one size stops allocating after the first few.
void QpWorkspace::reserve_rows(Eigen::Index q) {
  const Eigen::Index n = N_.rows();
  if (q <= N_.cols()) return;
  q = std::min(n, std::max(q, 2 * N_.cols()));
  N_.conservativeResize(n, q);
  V_.conservativeResize(n, q);
  L_.conservativeResize(q, q);
  for (Eigen::VectorXd* v : {&c_, &u_, &r_, &w_, &l_, &rhs_}) v->conservativeResize(q);
  equality_.resize(static_cast<std::size_t>(q), 0);
  id_.resize(static_cast<std::size_t>(q), -1);
  active_ids_.reserve(static_cast<std::size_t>(q));
  active_multipliers_.reserve(static_cast<std::size_t>(q));
}

/// For a new row a: z0 = H^-1 a and w = N^T H^-1 a = V^T a. Both stay valid while rows are
/// dropped (w loses the dropped entry), so the inner loop computes them once per row.
void QpWorkspace::prepare(const NormalSolver& factor, const Eigen::VectorXd& a) {
  z0_ = a;
  factor.solve_scaled_in_place(z0_);
  w_.head(q_).noalias() = V_.leftCols(q_).transpose() * a;
}

/// z = H* a and r = N* a for the prepared row (paper, Eq. 4.1): with S = N^T H^-1 N = L L^T,
/// r = S^-1 w and z = z0 - V r; r_ keeps L^-1 w on the way, the new row of L if a is added.
bool QpWorkspace::directions() {
  z_ = z0_;
  if (q_ == 0) return z_.allFinite();
  auto r = r_.head(q_);
  r = w_.head(q_);
  const auto L = L_.topLeftCorner(q_, q_);
  L.triangularView<Eigen::Lower>().solveInPlace(r);
  l_.head(q_) = r;
  L.transpose().triangularView<Eigen::Upper>().solveInPlace(r);
  z_.noalias() -= V_.leftCols(q_) * r;
  return r.allFinite() && z_.allFinite();
}

/// Appends the prepared row a (after directions(), with a^T z = zn > 0): S gains the row
/// [w^T, a^T z0], whose Cholesky row is [l^T, sqrt(a^T z0 - l^T l)] = [l^T, sqrt(zn)].
void QpWorkspace::add_row(const Eigen::VectorXd& a, double zn, double c, double u, bool equality,
                          long id) {
  reserve_rows(q_ + 1);
  N_.col(q_) = a;
  V_.col(q_) = z0_;
  if (q_ > 0) L_.row(q_).head(q_) = l_.head(q_).transpose();
  L_(q_, q_) = std::sqrt(zn);
  c_(q_) = c;
  u_(q_) = u;
  equality_[q_] = equality;
  id_[q_] = id;
  ++q_;
}

/// Removes active row j: its row and column leave S, so L loses row j, and the rows below lose
/// column j, whose contribution x x^T goes back in by a rank-one update (O(q^2), no refactoring).
void QpWorkspace::drop_row(Eigen::Index j) {
  for (Eigen::Index k = j; k + 1 < q_; ++k) {
    N_.col(k) = N_.col(k + 1);
    V_.col(k) = V_.col(k + 1);
    c_(k) = c_(k + 1);
    u_(k) = u_(k + 1);
    w_(k) = w_(k + 1);
    equality_[k] = equality_[k + 1];
    id_[k] = id_[k + 1];
  }
  const Eigen::Index m = q_ - 1 - j;  // rows below j
  auto x = rhs_.head(m);
  for (Eigen::Index i = 0; i < m; ++i) x(i) = L_(j + 1 + i, j);
  for (Eigen::Index i = j + 1; i < q_; ++i) {
    for (Eigen::Index k = 0; k < j; ++k) L_(i - 1, k) = L_(i, k);
    for (Eigen::Index k = j + 1; k <= i; ++k) L_(i - 1, k - 1) = L_(i, k);
  }
  for (Eigen::Index k = 0; k < m; ++k) {  // L~ L~^T + x x^T on the trailing m x m block
    const Eigen::Index kk = j + k;
    const double lkk = L_(kk, kk), r = std::hypot(lkk, x(k));
    const double c = r / lkk, s = x(k) / lkk;
    L_(kk, kk) = r;
    for (Eigen::Index i = k + 1; i < m; ++i) {
      double& lik = L_(j + i, kk);
      lik = (lik + s * x(i)) / c;
      x(i) = c * x(i) - s * lik;
    }
  }
  --q_;
}

/// v <- S^-1 v for the active rows' S = N^T H^-1 N = L L^T (v has q_ entries).
void QpWorkspace::solve_schur_in_place(Eigen::Ref<Eigen::VectorXd> v) const {
  const auto L = L_.topLeftCorner(q_, q_);
  L.triangularView<Eigen::Lower>().solveInPlace(v);
  L.transpose().triangularView<Eigen::Upper>().solveInPlace(v);
}

/// The minimizer on the active rows' manifold and its multipliers: S u = c - N^T x0,
/// x = x0 + V u (stationarity H x - b = N u).
bool QpWorkspace::recompute_multipliers() {
  x_ = x0_;
  if (q_ == 0) return true;
  auto u = u_.head(q_);
  u.noalias() = c_.head(q_) - N_.leftCols(q_).transpose() * x0_;
  solve_schur_in_place(u);
  x_.noalias() += V_.leftCols(q_) * u;
  return u.allFinite() && x_.allFinite();
}

/// The active inequality row with the most negative multiplier, or -1 if none is negative.
Eigen::Index QpWorkspace::most_negative_multiplier() const {
  Eigen::Index worst = -1;
  double most_negative = 0;
  for (Eigen::Index j = 0; j < q_; ++j)
    if (!equality_[j] && u_(j) < most_negative) most_negative = u_(j), worst = j;
  return worst;
}

/// x and u afresh from the active rows (rows whose multiplier came out negative leave, as
/// in the warm start), with one step of iterative refinement of the active rows' residual.
bool QpWorkspace::polish() {
  for (;;) {
    if (!recompute_multipliers()) return false;
    const Eigen::Index worst = most_negative_multiplier();
    if (worst < 0) break;
    drop_row(worst);
  }
  if (q_ == 0) return true;
  auto du = rhs_.head(q_);
  du.noalias() = c_.head(q_) - N_.leftCols(q_).transpose() * x_;
  solve_schur_in_place(du);
  u_.head(q_) += du;
  x_.noalias() += V_.leftCols(q_) * du;
  return du.allFinite();
}

QpStatus QpWorkspace::solve(const NormalSolver& factor, const Eigen::VectorXd& b,
                            const EqualityConstraints& eq, ConstraintOracle& oracle,
                            const QpSettings& settings, std::span<const long> warm_start) {
  iterations_ = 0;
  warm_kept_ = 0;
  message_.clear();
  active_ids_.clear();
  active_multipliers_.clear();
  const Eigen::Index n = b.size();
  reserve(n);
  q_ = 0;
  // Scaled variables x = D^-1 p make H well balanced (boundary columns are much smaller).
  const Eigen::VectorXd& d = factor.scaling();
  // Objective 1/2 x^T (D H D) x - (D b)^T x (same minimizer as p^T H p - 2 b^T p).
  x0_ = d.cwiseProduct(b);
  factor.solve_scaled_in_place(x0_);
  x_ = x0_;
  const auto dependent = [&] {
    message_ = "the active limits are numerically dependent";
    return QpStatus::kIllConditioned;
  };
  // A full step onto row a^T x = c, keeping the multipliers exact (any sign).
  const auto full_step = [&](double zn, double c, bool equality, long id) {
    const double t = (c - a_.dot(x_)) / zn;
    x_ += t * z_;
    u_.head(q_) -= t * r_.head(q_);
    add_row(a_, zn, c, t, equality, id);
  };

  // Equalities first; their multipliers are free in sign.
  for (Eigen::Index i = 0; i < eq.Q.rows(); ++i) {
    a_ = d.cwiseProduct(eq.Q.row(i).transpose());
    prepare(factor, a_);
    if (!directions()) return dependent();
    const double zn = z_.dot(a_);
    if (!(zn > 1e-14 * a_.squaredNorm())) {  // D H D has a unit diagonal
      message_ = "initial conditions are linearly dependent";
      return QpStatus::kIllConditioned;
    }
    full_step(zn, eq.z(i), true, -1);
  }

  // Warm start: the guessed rows as if they were equalities, then drop those whose multiplier
  // is negative until the rest form a dual feasible start (the paper's S-pair).
  if (!warm_start.empty()) {
    for (const long id : warm_start) {
      if (q_ >= n) break;
      double c = 0;
      oracle.constraint_into(id, a_, c);
      a_.array() *= d.array();
      prepare(factor, a_);
      if (!directions()) return dependent();
      // A guess nearly dependent on the rows already in (e.g. a neighbouring sample's row once
      // the columns that told them apart are committed) would make S ill conditioned: skip it.
      const double zn = z_.dot(a_);
      if (!(zn > 1e-6 * a_.squaredNorm())) continue;
      full_step(zn, c, false, id);
    }
    for (;;) {
      const Eigen::Index worst = most_negative_multiplier();
      if (worst < 0) break;
      drop_row(worst);
      if (!recompute_multipliers()) return dependent();
    }
    for (Eigen::Index j = 0; j < q_; ++j) warm_kept_ += equality_[j] ? 0 : 1;
  }

  bool polished = false;
  for (;;) {
    p_ = d.cwiseProduct(x_);
    const long next = oracle.most_violated(p_, settings.feasibility_tolerance);
    if (next < 0) {
      // Long solves accumulate rounding in the stepped x and u: recompute them on the active
      // set and check the limits again at that point (it moved by the drift only).
      if (polished || q_ == 0) break;
      polished = true;
      if (!polish()) return dependent();
      continue;
    }
    polished = false;
    double cn = 0;
    oracle.constraint_into(next, a_, cn);
    a_.array() *= d.array();
    prepare(factor, a_);
    double u_new = 0;
    for (;;) {  // step 2 of the paper: move until `next` is satisfied, dropping blocking rows
      if (settings.keep_going && !settings.keep_going()) {
        message_ = "cancelled";
        return QpStatus::kCancelled;
      }
      if (++iterations_ > settings.max_iterations) {
        message_ = "limit solver reached " + std::to_string(settings.max_iterations) +
                   " iterations while enforcing " + oracle.describe(next);
        return QpStatus::kMaxIterations;
      }
      if (!directions()) return dependent();
      // Partial step: the largest dual step keeping inequality multipliers >= 0.
      double t1 = kInf;
      Eigen::Index drop = 0;
      for (Eigen::Index j = 0; j < q_; ++j)
        if (!equality_[j] && r_(j) > 0 && u_(j) / r_(j) < t1) t1 = u_(j) / r_(j), drop = j;
      // Full step: the primal step that makes constraint `next` active.
      const double zn = z_.dot(a_);
      const double slack = a_.dot(x_) - cn;  // < 0 while violated
      const double t2 = q_ < n && zn > 1e-14 * a_.squaredNorm() ? -slack / zn : kInf;
      const double t = std::min(t1, t2);
      if (t == kInf) {
        message_ = oracle.describe(next) +
                   " cannot be met together with the initial conditions and the other "
                   "active limits";
        return QpStatus::kInfeasible;
      }
      u_.head(q_) -= t * r_.head(q_);
      u_new += t;
      if (t2 < kInf) x_ += t * z_;
      if (t == t2) {
        add_row(a_, zn, cn, u_new, false, next);
        break;
      }
      drop_row(drop);
    }
  }
  p_ = d.cwiseProduct(x_);
  Eigen::Index equalities = 0;
  for (Eigen::Index j = 0; j < q_; ++j) {
    if (equality_[j]) {
      ++equalities;  // always the leading rows: they are added first and never dropped
    } else {
      active_ids_.push_back(id_[j]);
      active_multipliers_.push_back(u_(j));
    }
  }
  lambda_.resize(equalities);
  lambda_ = u_.head(equalities);
  return QpStatus::kOptimal;
}

QpResult solve_qp(const NormalEquations& ne, const EqualityConstraints& eq,
                  ConstraintOracle& oracle, const QpSettings& settings) {
  QpResult out;
  const ScaledCholesky f(ne.H);
  if (!f.ok) {
    out.message = "the filtered basis is numerically rank deficient";
    return out;
  }
  return solve_qp(f, ne.b, eq, oracle, settings);
}

QpResult solve_qp(const NormalSolver& factor, const Eigen::VectorXd& b,
                  const EqualityConstraints& eq, ConstraintOracle& oracle,
                  const QpSettings& settings) {
  QpResult out;
  QpWorkspace ws;
  out.status = ws.solve(factor, b, eq, oracle, settings);
  out.iterations = ws.iterations();
  out.message = ws.message();
  if (out.status != QpStatus::kOptimal) return out;
  out.p = ws.p();
  out.active_ids.assign(ws.active_ids().begin(), ws.active_ids().end());
  out.active_multipliers.assign(ws.active_multipliers().begin(), ws.active_multipliers().end());
  out.active_constraints = static_cast<int>(out.active_ids.size());
  out.equality_multipliers = ws.equality_multipliers();
  return out;
}

}  // namespace quell
