// Max-error objective by a screened dense interior-point method (see the header). The search
// runs in deviations from the start x2 = (p2, t2) in the null space of the initial conditions,
// delta = sigma Z y with sigma = t2, so that every row's right-hand side is its slack at the
// start (O(1) after scaling) and no row's data cancels against a large trajectory value.
#include "objective_inf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace quell::detail {
namespace {

constexpr int kMaxRounds = 100;
constexpr int kMaxIterations = 120;
constexpr double kTolerance = 1e-11;  // primal residual and gap, in units of sigma
// Dual residual: near the optimum D = lambda / s spans 40 decades and the Newton solve loses
// digits, so it floors near 1e-9; its effect on the objective is |r_d . y| ~ 1e-8 sigma.
constexpr double kDualTolerance = 1e-8;
constexpr double kAddTolerance = 1e-9;  // a row outside the working set violated by more joins
constexpr double kStepToBoundary = 0.99;

struct Row {
  int family;  // 0: the error, 1 + i: limits[i]
  bool upper;
  long k;
};

/// Values M p' of a family at every sample.
Eigen::VectorXd family_values(const MaxErrorProblem& pr, int family, const Eigen::VectorXd& p) {
  if (family == 0) return *pr.N_tilde * p;
  const RowFamily& f = pr.limits[family - 1];
  return f.dense ? Eigen::VectorXd(*f.dense * p) : *f.banded * p;
}

/// Row g (over x = (p', t)) and bound h of g x <= h.
void row_into(const MaxErrorProblem& pr, const Row& row, Eigen::Ref<Eigen::RowVectorXd> g,
              double& h) {
  const Eigen::Index n = pr.N_tilde->cols();
  g.setZero();
  const double sign = row.upper ? 1.0 : -1.0;
  if (row.family == 0) {
    g.head(n) = sign * pr.N_tilde->row(row.k);
    g(n) = -1.0;
    h = sign * pr.d(row.k);
    return;
  }
  const RowFamily& f = pr.limits[row.family - 1];
  if (f.dense) {
    g.head(n) = sign * f.dense->row(row.k);
  } else {
    const BandedMatrix& M = *f.banded;
    g.segment(M.first_col[row.k], M.width) = sign * M.values.row(row.k);
  }
  h = row.upper ? *f.hi : -*f.lo;
}

/// What a family's bounds are measured against when deciding a row is violated.
double family_scale(const MaxErrorProblem& pr, int family, double sigma) {
  if (family == 0) return sigma;
  const RowFamily& f = pr.limits[family - 1];
  return std::max({f.lo ? std::abs(*f.lo) : 0.0, f.hi ? std::abs(*f.hi) : 0.0, sigma});
}

double step_length(const Eigen::VectorXd& s, const Eigen::VectorXd& ds, const Eigen::VectorXd& l,
                   const Eigen::VectorXd& dl) {
  double a = 1.0;
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    if (ds(i) < 0) a = std::min(a, -s(i) / ds(i));
    if (dl(i) < 0) a = std::min(a, -l(i) / dl(i));
  }
  return a;
}

/// Mehrotra predictor-corrector for min 1/2 y^T P y + c^T y s.t. G y <= h; false if it did not
/// converge in kMaxIterations.
bool interior_point(const Eigen::MatrixXd& P, const Eigen::VectorXd& c, const Eigen::MatrixXd& G,
                    const Eigen::VectorXd& h, Eigen::VectorXd& y, int& iterations,
                    const std::function<bool()>& keep_going, bool& cancelled) {
  const Eigen::Index m = G.rows(), r = G.cols();
  y = Eigen::VectorXd::Zero(r);
  Eigen::VectorXd s = h.cwiseMax(0.1), l = Eigen::VectorXd::Constant(m, 1.0 / double(m));
  Eigen::MatrixXd K(r, r), Gs(m, r);
  const double h_scale = 1 + h.lpNorm<Eigen::Infinity>();
  const double c_scale = 1 + c.lpNorm<Eigen::Infinity>();
  for (int it = 0; it < kMaxIterations; ++it, ++iterations) {
    if (keep_going && !keep_going()) {  // a DELETE of the job: each iteration is O(m r^2)
      cancelled = true;
      return false;
    }
    const Eigen::VectorXd r_d = P * y + c + G.transpose() * l;
    const Eigen::VectorXd r_p = G * y + s - h;
    const double gap = s.dot(l);
    if (r_p.lpNorm<Eigen::Infinity>() <= kTolerance * h_scale &&
        r_d.lpNorm<Eigen::Infinity>() <= kDualTolerance * c_scale && gap <= kTolerance)
      return true;
    const Eigen::VectorXd D = l.cwiseQuotient(s);
    Gs = G.array().colwise() * D.cwiseSqrt().array();
    K = P;
    K.selfadjointView<Eigen::Lower>().rankUpdate(Gs.transpose());
    K.diagonal().array() += 1e-13;  // the rows are O(1): only guards a rank-deficient set
    const Eigen::LDLT<Eigen::MatrixXd> factor(K.selfadjointView<Eigen::Lower>());
    if (factor.info() != Eigen::Success) return false;
    const auto direction = [&](const Eigen::VectorXd& rc_over_s, Eigen::VectorXd& dy,
                               Eigen::VectorXd& ds, Eigen::VectorXd& dl) {
      const Eigen::VectorXd rhs = -r_d - G.transpose() * (D.cwiseProduct(r_p) - rc_over_s);
      dy = factor.solve(rhs);
      dy += factor.solve(rhs - K.selfadjointView<Eigen::Lower>() * dy);  // one refinement
      const Eigen::VectorXd Gdy = G * dy;
      dl = D.cwiseProduct(Gdy + r_p) - rc_over_s;
      ds = -r_p - Gdy;
    };
    Eigen::VectorXd dy, ds, dl;
    direction(l, dy, ds, dl);  // affine: r_c = s o l, S^-1 r_c = l
    const double a_aff = step_length(s, ds, l, dl);
    const double mu = gap / double(m);
    const double mu_aff = (s + a_aff * ds).dot(l + a_aff * dl) / double(m);
    const double centering = std::pow(mu_aff / mu, 3);
    const Eigen::VectorXd r_c = (s.cwiseProduct(l) + ds.cwiseProduct(dl)).array() - centering * mu;
    direction(r_c.cwiseQuotient(s), dy, ds, dl);
    const double a = std::min(1.0, kStepToBoundary * step_length(s, ds, l, dl));
    y += a * dy;
    s += a * ds;
    l += a * dl;
    if (!y.allFinite()) return false;
  }
  return false;
}

}  // namespace

MaxErrorResult solve_max_error(const MaxErrorProblem& pr, const Eigen::VectorXd& start) {
  MaxErrorResult out;
  const Eigen::MatrixXd& Nt = *pr.N_tilde;
  const Eigen::Index n = Nt.cols(), N = n + 1, rows = Nt.rows();
  const int families = 1 + static_cast<int>(pr.limits.size());
  Eigen::VectorXd x2(N);
  x2.head(n) = start;
  const Eigen::VectorXd e2 = pr.d - Nt * start;
  x2(n) = e2.cwiseAbs().maxCoeff();
  const double sigma = x2(n);
  if (!(sigma > 0)) {  // tracks exactly: nothing to lower
    out.converged = true, out.p = start, out.t = 0;
    return out;
  }
  // Null space of [Q 0]: the columns of Z after the first c of a QR of its transpose.
  const Eigen::Index c = pr.eq.Q.rows();
  Eigen::MatrixXd Z = Eigen::MatrixXd::Identity(N, N);
  if (c > 0) {
    Eigen::MatrixXd At = Eigen::MatrixXd::Zero(N, c);
    At.topRows(n) = pr.eq.Q.transpose();
    Z = Eigen::HouseholderQR<Eigen::MatrixXd>(At).householderQ();
    Z = Z.rightCols(N - c).eval();
  }
  // Objective in y (divided by sigma for the LP, sigma^2 with a quadratic part).
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(N - c, N - c);
  Eigen::VectorXd cost = Eigen::VectorXd::Zero(N);
  cost(n) = 1.0;
  if (pr.l2) {
    const double E1 = static_cast<double>(rows);
    Eigen::MatrixXd Pf = Eigen::MatrixXd::Zero(N, N);
    Pf.topLeftCorner(n, n) = (2.0 / E1) * pr.l2->H;
    Pf(n, n) = 2.0 * pr.max_weight;
    cost.setZero();
    cost.head(n) = (-2.0 / E1) * pr.l2->b;
    cost += Pf * x2;
    P = Z.transpose() * Pf * Z;
    cost /= sigma;
  }
  const Eigen::VectorXd c_r = Z.transpose() * cost;

  // Working set: both sides of a grid of samples; the peaks of the start's error and the limit
  // rows with little slack at the start. Only local peaks join (here and in the rounds): the
  // rows beside a peak are nearly the same row, and the next round adds them if they bind.
  std::vector<std::vector<char>> in(2 * families, std::vector<char>(rows, 0));
  std::vector<Row> work;
  const auto add = [&](int f, bool upper, long k) {
    char& flag = in[2 * f + (upper ? 0 : 1)][k];
    if (!flag) flag = 1, work.push_back({f, upper, k});
  };
  // Rows of (f, upper) whose excess (row value - bound) is above `threshold` at a local peak.
  const auto add_peaks = [&](int f, bool upper, const Eigen::VectorXd& excess, double threshold) {
    for (long k = 0; k < rows; ++k)
      if (excess(k) > threshold && (k == 0 || excess(k) >= excess(k - 1)) &&
          (k + 1 == rows || excess(k) >= excess(k + 1)))
        add(f, upper, k);
  };
  const long grid = std::min<long>(4 * N, rows - 1);
  for (long i = 0; i <= grid; ++i) {
    const long k = std::lround(double(i) * double(rows - 1) / double(grid));
    add(0, true, k), add(0, false, k);
  }
  add_peaks(0, true, -e2, 0.5 * sigma);  // upper row: N~ p' - t <= d, i.e. -e <= t
  add_peaks(0, false, e2, 0.5 * sigma);
  for (int f = 1; f < families; ++f) {
    const RowFamily& fam = pr.limits[f - 1];
    const Eigen::VectorXd v = family_values(pr, f, start);
    const double near = 0.05 * family_scale(pr, f, sigma);
    if (fam.hi) add_peaks(f, true, v.array() - *fam.hi, -near);
    if (fam.lo) add_peaks(f, false, *fam.lo - v.array(), -near);
  }

  Eigen::VectorXd x = x2, y;
  Eigen::RowVectorXd g(N);
  for (out.rounds = 1; out.rounds <= kMaxRounds; ++out.rounds) {
    const Eigen::Index m = static_cast<Eigen::Index>(work.size());
    Eigen::MatrixXd G(m, N);
    Eigen::VectorXd h(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      double bound = 0;
      row_into(pr, work[i], g, bound);
      G.row(i) = g;
      h(i) = bound - g.dot(x2);  // slack at the start
    }
    Eigen::MatrixXd Gz = G * Z;
    for (Eigen::Index i = 0; i < m; ++i) {  // unit rows, right-hand sides in units of sigma
      const double norm = Gz.row(i).norm();
      const double scale = norm > 0 ? 1.0 / norm : 0.0;
      Gz.row(i) *= scale;
      h(i) *= scale / sigma;
    }
    if (!interior_point(P, c_r, Gz, h, y, out.iterations, pr.keep_going, out.cancelled)) {
      if (out.cancelled) {
        out.message = "cancelled";
        return out;
      }
      out.message = "the max-error interior-point method did not converge (round " +
                    std::to_string(out.rounds) + ", " + std::to_string(m) + " rows)";
      return out;
    }
    x = x2 + sigma * (Z * y);
    out.working_rows = m;
    // Rows the point violates join the working set; none: every row holds, x is optimal.
    const std::size_t before = work.size();
    const Eigen::VectorXd p = x.head(n);
    for (int f = 0; f < families; ++f) {
      const Eigen::VectorXd v = family_values(pr, f, p);
      const double tol = kAddTolerance * family_scale(pr, f, sigma);
      if (f == 0) {
        add_peaks(0, true, v - pr.d - Eigen::VectorXd::Constant(rows, x(n)), tol);
        add_peaks(0, false, pr.d - v - Eigen::VectorXd::Constant(rows, x(n)), tol);
        continue;
      }
      const RowFamily& fam = pr.limits[f - 1];
      if (fam.hi) add_peaks(f, true, v.array() - *fam.hi, tol);
      if (fam.lo) add_peaks(f, false, *fam.lo - v.array(), tol);
    }
    if (work.size() == before) break;
  }
  if (out.rounds > kMaxRounds) {
    out.message =
        "the max-error working set did not settle in " + std::to_string(kMaxRounds) + " rounds";
    return out;
  }
  out.p = x.head(n);
  out.t = (pr.d - Nt * out.p).cwiseAbs().maxCoeff();
  out.converged = true;
  return out;
}

}  // namespace quell::detail
