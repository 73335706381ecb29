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

constexpr int kMaxIterations = 80;
constexpr double kStepToBoundary = 0.995;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The limit rows a_i = N_r(k, :) / L_r, stacked limit by limit.
class Rows {
 public:
  Rows(const std::vector<BandLimit>& limits, Eigen::Index n) : limits_(limits), n_(n) {
    E_ = limits.front().Nr->rows();
    w_ = limits.front().Nr->width;
  }
  Eigen::Index size() const { return E_ * static_cast<Eigen::Index>(limits_.size()); }

  void times(const Eigen::VectorXd& p, Eigen::VectorXd& y) const {  // y = A p
    for (std::size_t l = 0; l < limits_.size(); ++l) {
      const BandedMatrix& N = *limits_[l].Nr;
      const double inv = 1.0 / limits_[l].value;
      double* out = y.data() + static_cast<Eigen::Index>(l) * E_;
      for (Eigen::Index k = 0; k < E_; ++k) {
        const double* r = N.values.data() + k * w_;
        const double* x = p.data() + N.first_col[k];
        double sum = 0;
        for (int a = 0; a < w_; ++a) sum += r[a] * x[a];
        out[k] = sum * inv;
      }
    }
  }

  void transpose_times(const Eigen::VectorXd& v, Eigen::VectorXd& x) const {  // x = A^T v
    x.setZero(n_);
    for (std::size_t l = 0; l < limits_.size(); ++l) {
      const BandedMatrix& N = *limits_[l].Nr;
      const double inv = 1.0 / limits_[l].value;
      const double* in = v.data() + static_cast<Eigen::Index>(l) * E_;
      for (Eigen::Index k = 0; k < E_; ++k) {
        const double* r = N.values.data() + k * w_;
        double* out = x.data() + N.first_col[k];
        const double c = in[k] * inv;
        for (int a = 0; a < w_; ++a) out[a] += c * r[a];
      }
    }
  }

  /// Stage blocks of A^T diag(c) A; rows with c below `skip` add nothing worth a rounding.
  void gram_into(const Eigen::VectorXd& c, double skip, Eigen::MatrixXd& terms) const {
    terms.setZero();
    const int w = w_;
    for (std::size_t l = 0; l < limits_.size(); ++l) {
      const BandedMatrix& N = *limits_[l].Nr;
      const double inv2 = 1.0 / (limits_[l].value * limits_[l].value);
      const double* ci = c.data() + static_cast<Eigen::Index>(l) * E_;
      for (Eigen::Index k = 0; k < E_; ++k) {
        const double ck = ci[k] * inv2;
        if (ck < skip) continue;
        const double* r = N.values.data() + k * w;
        double* T = terms.col(N.first_col[k]).data();
        for (int b = 0; b < w; ++b) {
          const double cb = ck * r[b];
          for (int a = b; a < w; ++a) T[a + b * w] += cb * r[a];  // lower triangle
        }
      }
    }
    for (Eigen::Index g = 0; g < terms.cols(); ++g) {
      double* T = terms.col(g).data();
      for (int b = 0; b < w; ++b)
        for (int a = b + 1; a < w; ++a) T[b + a * w] = T[a + b * w];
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
  Eigen::Index n_, E_ = 0;
  int w_ = 0;
};

/// Largest t > 0 keeping v + t dv >= 0 (infinite when nothing decreases).
double max_step(const Eigen::VectorXd& v, const Eigen::VectorXd& dv, double t) {
  const double* a = v.data();
  const double* d = dv.data();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (d[i] < 0) t = std::min(t, -a[i] / d[i]);
  return t;
}

}  // namespace

IpmResult solve_band_limits_ipm(StructuredNormal& factor, const Eigen::VectorXd& b,
                                const EqualityConstraints& eq, const std::vector<BandLimit>& limits,
                                const std::function<bool(double)>& progress) {
  IpmResult out;
  const Eigen::Index n = b.size();
  const int w = factor.degree() + 1;
  const Rows A(limits, n);
  const Eigen::Index m = A.size();

  // Start from the minimum without limits, slacks clipped away from zero.
  const LeastSquaresSolution start = solve_equality_constrained(factor, b, eq);
  if (!start.ok) return out;
  Eigen::VectorXd p = start.p, nu = start.lambda;
  Eigen::VectorXd y(m), su(m), sl(m), lu(m), ll(m);
  A.times(p, y);
  for (Eigen::Index i = 0; i < m; ++i) {
    su(i) = std::max(1.0 - y(i), 0.5);
    sl(i) = std::max(1.0 + y(i), 0.5);
  }
  // Dual scale: the objective's gradient b against the rows' size.
  const double b_scale = std::max(1e-300, b.cwiseAbs().maxCoeff());
  const double row_max = std::max(1e-300, A.max_entry());
  lu.setConstant(1e-2 * b_scale / (w * row_max));
  ll = lu;
  // A barrier term below 1e-14 of the smallest diagonal of H changes no digit of the step.
  const double skip = 1e-14 * factor.diagonal().minCoeff() / (row_max * row_max);

  Eigen::MatrixXd terms(w * w, n - w + 1);
  Eigen::VectorXd rpu(m), rpl(m), isu(m), isl(m), c(m), g(m), dsu(m), dsl(m), dlu(m), dll(m),
      ady(m), tu(m), tl(m), rd(n), Hp(n), x(n), dp(n), dnu;
  EqualityConstraints step_eq{eq.Q, Eigen::VectorXd()};
  // One Newton solve for the complementarity targets tu, tl (corrector: with_targets).
  const auto newton = [&](bool with_targets) {
    for (Eigen::Index i = 0; i < m; ++i) {
      const double t_u = with_targets ? tu(i) : 0.0, t_l = with_targets ? tl(i) : 0.0;
      g(i) = (t_u + lu(i) * rpu(i)) * isu(i) - lu(i) - (t_l + ll(i) * rpl(i)) * isl(i) + ll(i);
    }
    A.transpose_times(g, x);
    step_eq.z = eq.Q.rows() > 0 ? Eigen::VectorXd(eq.z - eq.Q * p) : Eigen::VectorXd();
    const LeastSquaresSolution s = solve_equality_constrained(factor, -rd - x, step_eq);
    if (!s.ok) return false;
    dp = s.p;
    dnu = s.lambda;
    A.times(dp, ady);
    for (Eigen::Index i = 0; i < m; ++i) {
      const double t_u = with_targets ? tu(i) : 0.0, t_l = with_targets ? tl(i) : 0.0;
      dsu(i) = -rpu(i) - ady(i);
      dsl(i) = -rpl(i) + ady(i);
      dlu(i) = (t_u - lu(i) * (su(i) + dsu(i))) * isu(i);
      dll(i) = (t_l - ll(i) * (sl(i) + dsl(i))) * isl(i);
    }
    return true;
  };
  const auto step_limit = [&] {
    return max_step(ll, dll, max_step(lu, dlu, max_step(sl, dsl, max_step(su, dsu, kInf))));
  };

  for (int it = 0; it < kMaxIterations; ++it) {
    out.iterations = it + 1;
    if (progress && !progress(static_cast<double>(it) / kMaxIterations)) {
      out.cancelled = true;
      return out;
    }
    Hp = factor.multiply(p);
    double gap = 0, primal = 0;
    for (Eigen::Index i = 0; i < m; ++i) {
      rpu(i) = y(i) + su(i) - 1.0;
      rpl(i) = -y(i) + sl(i) - 1.0;
      primal = std::max({primal, std::abs(rpu(i)), std::abs(rpl(i))});
      gap += su(i) * lu(i) + sl(i) * ll(i);
      isu(i) = 1.0 / su(i);
      isl(i) = 1.0 / sl(i);
      c(i) = lu(i) * isu(i) + ll(i) * isl(i);
      g(i) = lu(i) - ll(i);
    }
    A.transpose_times(g, x);
    rd = Hp - b + x;
    if (eq.Q.rows() > 0) rd.noalias() += eq.Q.transpose() * nu;
    const double mu = gap / static_cast<double>(2 * m);
    const double objective = std::abs(0.5 * p.dot(Hp) - b.dot(p));
    const double dual = rd.cwiseAbs().maxCoeff() / b_scale;
    out.worst_ratio = y.cwiseAbs().maxCoeff();
    if (primal <= 1e-10 && dual <= 1e-8 && gap <= 1e-13 * std::max(objective, 1e-300) &&
        out.worst_ratio <= 1.0 + 1e-9) {
      out.converged = true;
      out.p = p;
      return out;
    }
    A.gram_into(c, skip, terms);
    if (!factor.refactor(terms)) return out;
    if (!newton(false)) return out;  // predictor (affine scaling)
    const double a_aff = std::min(1.0, step_limit());
    double gap_aff = 0;
    for (Eigen::Index i = 0; i < m; ++i)
      gap_aff += (su(i) + a_aff * dsu(i)) * (lu(i) + a_aff * dlu(i)) +
                 (sl(i) + a_aff * dsl(i)) * (ll(i) + a_aff * dll(i));
    const double sigma = std::pow(std::clamp(gap_aff / gap, 0.0, 1.0), 3);
    for (Eigen::Index i = 0; i < m; ++i) {  // centring and Mehrotra's second-order term
      tu(i) = sigma * mu - dsu(i) * dlu(i);
      tl(i) = sigma * mu - dsl(i) * dll(i);
    }
    if (!newton(true)) return out;  // corrector
    const double step = std::min(1.0, kStepToBoundary * step_limit());
    p += step * dp;
    if (nu.size() > 0) nu += step * dnu;
    su += step * dsu;
    sl += step * dsl;
    lu += step * dlu;
    ll += step * dll;
    A.times(p, y);
  }
  return out;
}

}  // namespace quell::detail
