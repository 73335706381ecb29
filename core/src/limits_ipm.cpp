// Mehrotra predictor-corrector on the stage-form factor (see the header). Rows are scaled to
// |a_i^T p| <= 1 (a_i = row of N_r / L_r); each has two slacks, s_u = 1 - y and s_l = 1 + y,
// with multipliers lambda_u, lambda_l >= 0. Newton step (D = lambda_u/s_u + lambda_l/s_l):
//   (H + A^T D A) dp + Q^T dnu = -r_d - A^T g,  Q dp = -(Q p - z).
// The loops over rows are written out and fused: there are (limits x samples) rows, several
// per knot span, and they, not the O(n) factorization, set the cost of an iteration.
#include "limits_ipm.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quell::detail {
namespace {

constexpr int kIpmMinControlPoints = 800;  // measured crossover, tests/bench/README.md
constexpr int kMaxIterations = 80;
constexpr int kMaxRounds = 4;    // screening rounds (each a full interior-point solve)
constexpr double kScreen = 0.5;  // rows with |a_i^T p| / L_r above this at the start are kept
constexpr double kStepToBoundary = 0.995;

/// The limit rows a_i = N_r(k, :) / L_r, stacked limit by limit; `each` visits row i with its
/// entries (scaled by 1 / L_r), their first column and count.
class Rows {
 public:
  explicit Rows(const std::vector<BandLimit>& limits) : limits_(limits) {
    E_ = limits.front().Nr->rows();
    w_ = limits.front().Nr->width;
  }
  /// Every row (ids empty) or only the rows `ids` (ascending global ids l E + k).
  Rows(const std::vector<BandLimit>& limits, std::vector<Eigen::Index> ids) : Rows(limits) {
    ids_ = std::move(ids);
    subset_ = true;
  }
  Eigen::Index size() const {
    return subset_ ? static_cast<Eigen::Index>(ids_.size())
                   : E_ * static_cast<Eigen::Index>(limits_.size());
  }
  int width() const { return w_; }

  /// f(i, row, first): row i of this set (i counts from 0), entries scaled by 1 / L_r. Kept
  /// ids ascend, so the limit changes rarely and no id is divided.
  template <class F>
  void each(F&& f) const {
    double row[16];
    Eigen::Index j = 0;
    for (std::size_t l = 0; l < limits_.size(); ++l) {
      const BandedMatrix& N = *limits_[l].Nr;
      const double inv = 1.0 / limits_[l].value;
      const Eigen::Index base = static_cast<Eigen::Index>(l) * E_, end = base + E_;
      const auto visit = [&](Eigen::Index i, Eigen::Index k) {
        const double* r = N.values.data() + k * w_;
        for (int a = 0; a < w_; ++a) row[a] = r[a] * inv;
        f(i, static_cast<const double*>(row), N.first_col[k]);
      };
      if (!subset_) {
        for (Eigen::Index k = 0; k < E_; ++k) visit(base + k, k);
        continue;
      }
      for (; j < static_cast<Eigen::Index>(ids_.size()) && ids_[j] < end; ++j)
        visit(j, ids_[j] - base);
    }
  }

  /// The largest row entry |a_i|, for the skip threshold.
  double max_entry() const {
    double m = 0;
    for (const BandLimit& l : limits_)
      m = std::max(m, l.Nr->values.cwiseAbs().maxCoeff() / l.value);
    return m;
  }

 private:
  const std::vector<BandLimit>& limits_;
  Eigen::Index E_ = 0;
  int w_ = 0;
  std::vector<Eigen::Index> ids_;
  bool subset_ = false;
};

double dot(const double* r, const double* x, int w) {
  double s = 0;
  for (int a = 0; a < w; ++a) s += r[a] * x[a];
  return s;
}

void axpy(double c, const double* r, double* x, int w) {
  for (int a = 0; a < w; ++a) x[a] += c * r[a];
}

/// Largest t with v + t dv >= 0, folded into `t`.
void limit_step(double v, double dv, double& t) {
  if (dv < 0) t = std::min(t, -v / dv);
}

/// The interior-point iterations on the rows A, from the minimum without limits.
IpmResult run(StructuredNormal& factor, const Eigen::VectorXd& b, const EqualityConstraints& eq,
              const Rows& A, const LeastSquaresSolution& start,
              const std::function<bool(double)>& progress) {
  IpmResult out;
  const Eigen::Index n = b.size();
  const int w = A.width();
  const Eigen::Index m = A.size();
  if (m == 0) {
    out.converged = true;
    out.p = start.p;
    return out;
  }
  // Slacks at the start clipped away from zero.
  Eigen::VectorXd p = start.p, nu = start.lambda;
  Eigen::VectorXd y(m), su(m), sl(m), lu(m), ll(m), ady(m), pu(m), pl(m);
  A.each([&](Eigen::Index i, const double* r, int first) { y(i) = dot(r, p.data() + first, w); });
  su = (1.0 - y.array()).max(0.5).matrix();
  sl = (1.0 + y.array()).max(0.5).matrix();
  // Dual scale: the objective's gradient b against the rows' size.
  const double b_scale = std::max(1e-300, b.cwiseAbs().maxCoeff());
  const double row_max = std::max(1e-300, A.max_entry());
  lu.setConstant(1e-2 * b_scale / (w * row_max));
  ll = lu;
  // A barrier term below 1e-14 of the smallest diagonal of H changes no digit of the step.
  const double skip = 1e-14 * factor.diagonal().minCoeff() / (row_max * row_max);

  Eigen::MatrixXd terms(w * w, n - w + 1);
  Eigen::VectorXd rd(n), Hp(n), x_dual(n), x_step(n), dp(n), dnu;
  EqualityConstraints step_eq{eq.Q, Eigen::VectorXd()};
  const auto solve_step = [&]() {  // dp, dnu for the right-hand side -r_d - A^T g in x_step
    step_eq.z = eq.Q.rows() > 0 ? Eigen::VectorXd(eq.z - eq.Q * p) : Eigen::VectorXd();
    const LeastSquaresSolution s = solve_equality_constrained(factor, -rd - x_step, step_eq);
    if (!s.ok) return false;
    dp = s.p;
    dnu = s.lambda;
    return true;
  };
  // Row i's step for dy = a_i^T dp and targets t_u, t_l: ds_u = -r_pu - dy, ds_l = -r_pl + dy,
  // dlambda = (t - lambda (s + ds)) / s.
  struct Delta {
    double su, sl, lu, ll;
  };
  const auto delta = [&](Eigen::Index i, double dy, double t_u, double t_l) {
    const double rpu = y(i) + su(i) - 1.0, rpl = -y(i) + sl(i) - 1.0;
    Delta d;
    d.su = -rpu - dy;
    d.sl = -rpl + dy;
    d.lu = (t_u - lu(i) * (su(i) + d.su)) / su(i);
    d.ll = (t_l - ll(i) * (sl(i) + d.sl)) / sl(i);
    return d;
  };
  // g_i of the reduced system for targets t_u, t_l.
  const auto g_of = [&](Eigen::Index i, double t_u, double t_l) {
    const double rpu = y(i) + su(i) - 1.0, rpl = -y(i) + sl(i) - 1.0;
    return (t_u + lu(i) * rpu) / su(i) - lu(i) - (t_l + ll(i) * rpl) / sl(i) + ll(i);
  };

  for (int it = 0; it < kMaxIterations; ++it) {
    out.iterations = it + 1;
    if (progress && !progress(static_cast<double>(it) / kMaxIterations)) {
      out.cancelled = true;
      return out;
    }
    // Pass 1: residuals, A^T (lambda_u - lambda_l), the predictor's A^T g and the barrier
    // Hessian's stage blocks.
    Hp = factor.multiply(p);
    double gap = 0, primal = 0, worst = 0;
    x_dual.setZero();
    x_step.setZero();
    terms.setZero();
    A.each([&](Eigen::Index i, const double* r, int first) {
      const double rpu = y(i) + su(i) - 1.0, rpl = -y(i) + sl(i) - 1.0;
      primal = std::max({primal, std::abs(rpu), std::abs(rpl)});
      worst = std::max(worst, std::abs(y(i)));
      gap += su(i) * lu(i) + sl(i) * ll(i);
      axpy(lu(i) - ll(i), r, x_dual.data() + first, w);
      axpy(g_of(i, 0.0, 0.0), r, x_step.data() + first, w);
      const double c = lu(i) / su(i) + ll(i) / sl(i);
      if (c < skip) return;
      double* T = terms.col(first).data();
      for (int bb = 0; bb < w; ++bb)
        for (int a = bb; a < w; ++a) T[a + bb * w] += c * r[bb] * r[a];  // lower triangle
    });
    for (Eigen::Index g = 0; g < terms.cols(); ++g) {
      double* T = terms.col(g).data();
      for (int bb = 0; bb < w; ++bb)
        for (int a = bb + 1; a < w; ++a) T[bb + a * w] = T[a + bb * w];
    }
    rd = Hp - b + x_dual;
    if (eq.Q.rows() > 0) rd.noalias() += eq.Q.transpose() * nu;
    const double mu = gap / static_cast<double>(2 * m);
    const double objective = std::abs(0.5 * p.dot(Hp) - b.dot(p));
    const double dual = rd.cwiseAbs().maxCoeff() / b_scale;
    out.worst_ratio = worst;
    if (primal <= 1e-10 && dual <= 1e-8 && gap <= 1e-13 * std::max(objective, 1e-300) &&
        worst <= 1.0 + 1e-9) {
      out.converged = true;
      out.p = p;
      return out;
    }
    if (!factor.refactor(terms) || !solve_step()) return out;  // predictor (affine scaling)
    // Pass 2: the predictor's step limit and gap (a polynomial in the step), Mehrotra's
    // second-order products.
    double t_aff = 1.0, g0 = 0, g1 = 0, g2 = 0;
    A.each([&](Eigen::Index i, const double* r, int first) {
      const Delta d = delta(i, dot(r, dp.data() + first, w), 0.0, 0.0);
      limit_step(su(i), d.su, t_aff);
      limit_step(sl(i), d.sl, t_aff);
      limit_step(lu(i), d.lu, t_aff);
      limit_step(ll(i), d.ll, t_aff);
      g0 += su(i) * lu(i) + sl(i) * ll(i);
      g1 += su(i) * d.lu + d.su * lu(i) + sl(i) * d.ll + d.sl * ll(i);
      g2 += d.su * d.lu + d.sl * d.ll;
      pu(i) = d.su * d.lu;
      pl(i) = d.sl * d.ll;
    });
    const double gap_aff = g0 + t_aff * g1 + t_aff * t_aff * g2;
    const double sigma_mu = std::pow(std::clamp(gap_aff / gap, 0.0, 1.0), 3) * mu;
    // Pass 3: the corrector's right-hand side.
    x_step.setZero();
    A.each([&](Eigen::Index i, const double* r, int first) {
      axpy(g_of(i, sigma_mu - pu(i), sigma_mu - pl(i)), r, x_step.data() + first, w);
    });
    if (!solve_step()) return out;
    // Pass 4: the corrector's step limit; pass 5: the step.
    double t_max = std::numeric_limits<double>::infinity();
    A.each([&](Eigen::Index i, const double* r, int first) {
      ady(i) = dot(r, dp.data() + first, w);
      const Delta d = delta(i, ady(i), sigma_mu - pu(i), sigma_mu - pl(i));
      limit_step(su(i), d.su, t_max);
      limit_step(sl(i), d.sl, t_max);
      limit_step(lu(i), d.lu, t_max);
      limit_step(ll(i), d.ll, t_max);
    });
    const double step = std::min(1.0, kStepToBoundary * t_max);
    for (Eigen::Index i = 0; i < m; ++i) {
      const Delta d = delta(i, ady(i), sigma_mu - pu(i), sigma_mu - pl(i));
      su(i) += step * d.su;
      sl(i) += step * d.sl;
      lu(i) += step * d.lu;
      ll(i) += step * d.ll;
      y(i) += step * ady(i);  // y = A p stays exact up to rounding
    }
    p += step * dp;
    if (nu.size() > 0) nu += step * dnu;
  }
  return out;
}

}  // namespace

int& ipm_min_control_points() {
  static int threshold = kIpmMinControlPoints;
  return threshold;
}

IpmResult solve_band_limits_ipm(StructuredNormal& factor, const Eigen::VectorXd& b,
                                const EqualityConstraints& eq, const std::vector<BandLimit>& limits,
                                const std::function<bool(double)>& progress) {
  IpmResult out;
  const Rows all(limits);
  if (all.width() > 16) return out;  // degree <= 9 (bspline.hpp)
  const LeastSquaresSolution start = solve_equality_constrained(factor, b, eq);
  if (!start.ok) return out;
  // Screening: rows far inside their limit at the unconstrained minimum start out of the
  // problem. A point optimal on the kept rows that also satisfies every other row is optimal
  // for all of them (the others take zero multipliers), so this changes the work, not the
  // answer; rows found violated join and the solve repeats.
  Eigen::VectorXd y(all.size());
  const int w = all.width();
  const auto evaluate = [&](const Eigen::VectorXd& p) {
    all.each(
        [&](Eigen::Index i, const double* r, int first) { y(i) = dot(r, p.data() + first, w); });
  };
  evaluate(start.p);
  std::vector<char> kept(static_cast<std::size_t>(all.size()), 0);
  for (Eigen::Index i = 0; i < all.size(); ++i) kept[i] = std::abs(y(i)) > kScreen;
  for (int round = 0; round < kMaxRounds; ++round) {
    std::vector<Eigen::Index> ids;
    for (Eigen::Index i = 0; i < all.size(); ++i)
      if (kept[i]) ids.push_back(i);
    const int total = out.iterations;
    out = run(factor, b, eq, Rows(limits, std::move(ids)), start, progress);
    out.iterations += total;
    if (!out.converged) return out;
    evaluate(out.p);
    bool violated = false;
    for (Eigen::Index i = 0; i < all.size(); ++i) {
      if (kept[i] || std::abs(y(i)) <= 1.0 + 1e-9) continue;
      violated = true;
      kept[i] = 1;
    }
    // Rows that came close join too, so that one more round usually suffices.
    if (!violated) {
      out.worst_ratio = y.cwiseAbs().maxCoeff();
      return out;
    }
    for (Eigen::Index i = 0; i < all.size(); ++i) kept[i] = kept[i] || std::abs(y(i)) > kScreen;
    out.converged = false;
  }
  return out;
}

}  // namespace quell::detail
