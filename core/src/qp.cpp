// Goldfarb-Idnani dual active-set method. Starts from the unconstrained minimum (or from a
// guessed active set), adds the most violated constraint at each major step and keeps the
// multipliers dual feasible, so that the first primal feasible point is optimal. H* and N* of
// the paper are applied through a Cholesky factor of H and V = H^-1 N for the active set N
// (small Schur complement S = N^T V refactored per step), which keeps the code short; the
// active set stays small (tens of rows). All storage lives in QpWorkspace and is reused.
#include "quell/qp.hpp"

#include <limits>

namespace quell {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

}  // namespace

void QpWorkspace::reserve(Eigen::Index n) {
  if (N_.rows() == n) return;
  N_.resize(n, n);
  V_.resize(n, n);
  S_.resize(n, n);
  for (Eigen::VectorXd* v : {&c_, &u_, &x_, &x0_, &z_, &r_, &a_, &rhs_, &p_}) v->resize(n);
  equality_.assign(static_cast<std::size_t>(n), 0);
  id_.assign(static_cast<std::size_t>(n), -1);
  active_ids_.reserve(static_cast<std::size_t>(n));
  active_multipliers_.reserve(static_cast<std::size_t>(n));
}

/// z = H* a and r = N* a for a new row a (paper, Eq. 4.1): with S = N^T H^-1 N,
/// r = S^-1 N^T H^-1 a and z = H^-1 a - (H^-1 N) r.
bool QpWorkspace::directions(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::VectorXd& a) {
  z_ = a;
  llt.solveInPlace(z_);
  if (q_ == 0) return z_.allFinite();
  for (Eigen::Index i = 0; i < q_; ++i) {
    rhs_(i) = V_.col(i).dot(a);
    for (Eigen::Index j = 0; j <= i; ++j) S_(i, j) = N_.col(i).dot(V_.col(j));
  }
  Eigen::Ref<Eigen::MatrixXd> s = S_.topLeftCorner(q_, q_);
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> chol(s);  // in place, no allocation
  if (chol.info() != Eigen::Success) return false;
  auto r = r_.head(q_);
  r = rhs_.head(q_);
  chol.solveInPlace(r);
  z_.noalias() -= V_.leftCols(q_) * r;
  return r.allFinite() && z_.allFinite();
}

void QpWorkspace::add_row(const Eigen::LLT<Eigen::MatrixXd>& llt, const Eigen::VectorXd& a,
                          double c, double u, bool equality, long id) {
  N_.col(q_) = a;
  auto v = V_.col(q_);
  v = a;
  llt.solveInPlace(v);
  c_(q_) = c;
  u_(q_) = u;
  equality_[q_] = equality;
  id_[q_] = id;
  ++q_;
}

void QpWorkspace::drop_row(Eigen::Index j) {
  for (Eigen::Index k = j; k + 1 < q_; ++k) {
    N_.col(k) = N_.col(k + 1);
    V_.col(k) = V_.col(k + 1);
    c_(k) = c_(k + 1);
    u_(k) = u_(k + 1);
    equality_[k] = equality_[k + 1];
    id_[k] = id_[k + 1];
  }
  --q_;
}

/// The minimizer on the active rows' manifold and its multipliers: S u = c - N^T x0,
/// x = x0 + V u (stationarity H x - b = N u).
bool QpWorkspace::recompute_multipliers() {
  for (Eigen::Index i = 0; i < q_; ++i) {
    rhs_(i) = c_(i) - N_.col(i).dot(x0_);
    for (Eigen::Index j = 0; j <= i; ++j) S_(i, j) = N_.col(i).dot(V_.col(j));
  }
  x_ = x0_;
  if (q_ == 0) return true;
  Eigen::Ref<Eigen::MatrixXd> s = S_.topLeftCorner(q_, q_);
  const Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> chol(s);
  if (chol.info() != Eigen::Success) return false;
  auto u = u_.head(q_);
  u = rhs_.head(q_);
  chol.solveInPlace(u);
  x_.noalias() += V_.leftCols(q_) * u;
  return x_.allFinite();
}

QpStatus QpWorkspace::solve(const ScaledCholesky& factor, const Eigen::VectorXd& b,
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
  const Eigen::VectorXd& d = factor.d;
  const Eigen::LLT<Eigen::MatrixXd>& llt = factor.llt;
  // Objective 1/2 x^T (D H D) x - (D b)^T x (same minimizer as p^T H p - 2 b^T p).
  x0_ = d.cwiseProduct(b);
  llt.solveInPlace(x0_);
  x_ = x0_;
  const auto dependent = [&] {
    message_ = "the active limits are numerically dependent";
    return QpStatus::kIllConditioned;
  };
  // A full step onto row a^T x = c, keeping the multipliers exact (any sign).
  const auto full_step = [&](double c, bool equality, long id) {
    const double t = (c - a_.dot(x_)) / z_.dot(a_);
    x_ += t * z_;
    u_.head(q_) -= t * r_.head(q_);
    add_row(llt, a_, c, t, equality, id);
  };

  // Equalities first; their multipliers are free in sign.
  for (Eigen::Index i = 0; i < eq.Q.rows(); ++i) {
    a_ = d.cwiseProduct(eq.Q.row(i).transpose());
    if (!directions(llt, a_)) return dependent();
    if (!(z_.dot(a_) > 1e-14 * a_.squaredNorm())) {  // D H D has a unit diagonal
      message_ = "initial conditions are linearly dependent";
      return QpStatus::kIllConditioned;
    }
    full_step(eq.z(i), true, -1);
  }

  // Warm start: the guessed rows as if they were equalities, then drop those whose multiplier
  // is negative until the rest form a dual feasible start (the paper's S-pair).
  if (!warm_start.empty()) {
    for (const long id : warm_start) {
      if (q_ >= n) break;
      double c = 0;
      oracle.constraint_into(id, a_, c);
      a_.array() *= d.array();
      if (!directions(llt, a_)) return dependent();
      // A guess nearly dependent on the rows already in (e.g. a neighbouring sample's row once
      // the columns that told them apart are committed) would make S ill conditioned: skip it.
      if (!(z_.dot(a_) > 1e-6 * a_.squaredNorm())) continue;
      full_step(c, false, id);
    }
    for (;;) {
      Eigen::Index worst = -1;
      double most_negative = 0;
      for (Eigen::Index j = 0; j < q_; ++j)
        if (!equality_[j] && u_(j) < most_negative) most_negative = u_(j), worst = j;
      if (worst < 0) break;
      drop_row(worst);
      if (!recompute_multipliers()) return dependent();
    }
    for (Eigen::Index j = 0; j < q_; ++j) warm_kept_ += equality_[j] ? 0 : 1;
  }

  for (;;) {
    p_ = d.cwiseProduct(x_);
    const long next = oracle.most_violated(p_, settings.feasibility_tolerance);
    if (next < 0) break;
    double cn = 0;
    oracle.constraint_into(next, a_, cn);
    a_.array() *= d.array();
    double u_new = 0;
    for (;;) {  // step 2 of the paper: move until `next` is satisfied, dropping blocking rows
      if (++iterations_ > settings.max_iterations) {
        message_ = "limit solver reached " + std::to_string(settings.max_iterations) +
                   " iterations while enforcing " + oracle.describe(next);
        return QpStatus::kMaxIterations;
      }
      if (!directions(llt, a_)) return dependent();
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
        add_row(llt, a_, cn, u_new, false, next);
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
  QpWorkspace ws;
  out.status = ws.solve(f, ne.b, eq, oracle, settings);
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
