// Vector fitting of Eq. 1 to a measured FRF: pole relocation with relaxation, then residues.
//
// Notation (Gustavsen and Semlyen 1999; Gustavsen 2006): x is the working variable (s / w0, or
// z for sampled data, identify_detail.hpp). Model G(x) = sum_n c_n phi_n(x) in the real
// partial-fraction basis. One relocation solves, in the weighted least-squares sense,
//   sum_n c_n phi_n(x_k) - G_k (sum_n c~_n phi_n(x_k) + d~) = 0,
// with the relaxation row Re sum_k sigma(x_k) = K; the new poles are the zeros of
// sigma(x) = c~^T (xI - A)^-1 b + d~, i.e. eig(A - b c~^T / d~) in the real block form of A.
#include <algorithm>
#include <cmath>
#include <limits>

#include "identify_detail.hpp"

namespace quell::detail {

// Least squares min ||M x - rhs|| with every column of M normalised first (conditioning).
Eigen::VectorXd solve_scaled(Eigen::MatrixXd M, const Eigen::VectorXd& rhs) {
  Eigen::VectorXd scale(M.cols());
  for (Eigen::Index c = 0; c < M.cols(); ++c) {
    const double norm = M.col(c).norm();
    scale(c) = norm > 0 ? 1 / norm : 1;
    M.col(c) *= scale(c);
  }
  Eigen::VectorXd x = M.colPivHouseholderQr().solve(rhs);
  return x.cwiseProduct(scale);
}

// Zeros of sigma, stabilized.
Poles zeros_of_sigma(const Poles& poles, const Eigen::VectorXd& c_tilde, double d_tilde,
                     bool discrete) {
  const Eigen::Index N = column_count(poles);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(N);
  Eigen::Index col = 0;
  for (const Complex& a : poles) {
    if (is_pair(a)) {
      A(col, col) = a.real();
      A(col, col + 1) = a.imag();
      A(col + 1, col) = -a.imag();
      A(col + 1, col + 1) = a.real();
      b(col) = 2;
      col += 2;
    } else {
      A(col, col) = a.real();
      b(col) = 1;
      col += 1;
    }
  }
  const Eigen::MatrixXd Z = A - b * c_tilde.transpose() / d_tilde;
  const Eigen::VectorXcd zeros = Eigen::EigenSolver<Eigen::MatrixXd>(Z, false).eigenvalues();
  Poles next;
  for (Eigen::Index i = 0; i < zeros.size(); ++i) {
    if (zeros(i).imag() < 0) continue;  // a pair is kept by its upper member
    next.push_back(stabilized(zeros(i), discrete));
  }
  return next;
}

namespace {

// One relaxed relocation step (Gustavsen 2006).
Poles relocation_step(const Poles& poles, const Problem& p) {
  const Eigen::MatrixXcd phi = basis(poles, p.x);
  const Eigen::Index K = phi.rows();
  const Eigen::Index N = phi.cols();
  Eigen::MatrixXcd rows(K, 2 * N + 1);
  rows.leftCols(N) = p.w.asDiagonal() * phi;
  const Eigen::VectorXcd wg = p.w.cast<Complex>().cwiseProduct(p.g);
  rows.middleCols(N, N) = -(wg.asDiagonal() * phi);
  rows.col(2 * N) = -wg;
  Eigen::MatrixXd M(2 * K + 1, 2 * N + 1);
  M.topRows(2 * K) = stack(rows);
  // Relaxation: Re sum_k sigma(x_k) = K, scaled to the size of the data rows.
  const double scale = wg.norm() / static_cast<double>(K);
  M.row(2 * K).setZero();
  M.row(2 * K).segment(N, N) = scale * phi.colwise().sum().real();
  M(2 * K, 2 * N) = scale * static_cast<double>(K);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * K + 1);
  rhs(2 * K) = scale * static_cast<double>(K);
  Eigen::VectorXd x = solve_scaled(M, rhs);
  double d_tilde = x(2 * N);
  if (!(std::abs(d_tilde) > 1e-8)) {
    // Degenerate relaxation: fall back to the classic normalisation d~ = 1.
    d_tilde = 1;
    x.head(2 * N) = solve_scaled(M.topRows(2 * K).leftCols(2 * N), -M.topRows(2 * K).col(2 * N));
  }
  return zeros_of_sigma(poles, x.segment(N, N), d_tilde, p.discrete);
}

}  // namespace

// Largest pole displacement relative to the pole's size; infinity if the structure changed.
double pole_change(Poles a, Poles b) {
  if (a.size() != b.size()) return std::numeric_limits<double>::infinity();
  const auto order = [](const Complex& u, const Complex& v) {
    return u.imag() != v.imag() ? u.imag() < v.imag() : u.real() < v.real();
  };
  std::sort(a.begin(), a.end(), order);
  std::sort(b.begin(), b.end(), order);
  double change = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (is_pair(a[i]) != is_pair(b[i])) return std::numeric_limits<double>::infinity();
    change = std::max(change, std::abs(a[i] - b[i]) / std::abs(b[i]));
  }
  return change;
}

// Starting poles: M lightly damped pairs spread linearly over the band (Gustavsen and Semlyen
// 1999, sec. 4; on the seed plants this settles in 15 relocations, log spacing in 23).
Poles starting_poles(const Problem& p, int modes) {
  // Band edges in rad/s: recovered from the working variable.
  const auto omega = [&](const Complex& x) {
    return p.discrete ? std::arg(x) / p.sample_time_s : x.imag() * p.omega0;
  };
  const double lo = omega(p.x.front());
  const double hi = omega(p.x.back());
  Poles poles;
  for (int i = 0; i < modes; ++i) {
    const double t = modes == 1 ? 0.5 : static_cast<double>(i) / (modes - 1);
    const double beta = lo + (hi - lo) * t;
    const Complex s(-beta / 100, beta);
    poles.push_back(p.discrete ? std::exp(s * p.sample_time_s) : s / p.omega0);
  }
  return poles;
}

Eigen::Index column_count(const Poles& poles) {
  Eigen::Index n = 0;
  for (const Complex& a : poles) n += is_pair(a) ? 2 : 1;
  return n;
}

Eigen::MatrixXcd basis(const Poles& poles, const std::vector<Complex>& x) {
  const Eigen::Index K = static_cast<Eigen::Index>(x.size());
  Eigen::MatrixXcd phi(K, column_count(poles));
  const Complex j(0, 1);
  Eigen::Index col = 0;
  for (const Complex& a : poles) {
    for (Eigen::Index k = 0; k < K; ++k) {
      const Complex u = reciprocal(x[k] - a);
      if (is_pair(a)) {
        const Complex v = reciprocal(x[k] - std::conj(a));
        phi(k, col) = u + v;
        phi(k, col + 1) = j * u - j * v;
      } else {
        phi(k, col) = u;
      }
    }
    col += is_pair(a) ? 2 : 1;
  }
  return phi;
}

Complex stabilized(Complex pole, bool discrete) {
  constexpr double kMargin = 1e-9;
  if (!discrete) {
    // Reflect into the left half plane; keep off the imaginary axis.
    const double magnitude = std::max(std::abs(pole), kMargin);
    return {std::min(-std::abs(pole.real()), -kMargin * magnitude), pole.imag()};
  }
  // Reflect into the unit circle (z -> 1 / z*); keep off it. A real pole must stay positive to
  // have a continuous counterpart (z = exp(p Ts)).
  double radius = std::abs(pole);
  if (radius > 1) {
    pole /= radius * radius;
    radius = 1 / radius;
  }
  if (radius > 1 - kMargin) pole *= (1 - kMargin) / radius;
  if (!is_pair(pole)) pole = std::max(pole.real(), 1e-6);
  return pole;
}

Eigen::VectorXd fit_residues(const Poles& poles, const Problem& p, bool unity_dc_gain) {
  const Eigen::MatrixXcd phi = basis(poles, p.x);
  const Eigen::MatrixXd M = stack(Eigen::MatrixXcd(p.w.asDiagonal() * phi));
  const Eigen::VectorXd rhs = stack(Eigen::VectorXcd(p.w.cast<Complex>().cwiseProduct(p.g)));
  if (!unity_dc_gain) return solve_scaled(M, rhs);
  // g^T c = 1 with g = phi(dc) (real): c = g / |g|^2 + Z y, Z an orthonormal basis of the
  // complement of g (from its Householder QR).
  const Eigen::VectorXd g = basis(poles, {p.dc_point()}).row(0).real().transpose();
  const Eigen::Index N = g.size();
  const Eigen::VectorXd c0 = g / g.squaredNorm();
  if (N == 1) return c0;
  const Eigen::MatrixXd Q = g.householderQr().householderQ();
  const Eigen::MatrixXd Z = Q.rightCols(N - 1);
  return c0 + Z * solve_scaled(M * Z, rhs - M * c0);
}

double weighted_cost(const Poles& poles, const Eigen::VectorXd& c, const Problem& p) {
  const Eigen::VectorXcd fit = basis(poles, p.x) * c.cast<Complex>();
  return (p.w.cast<Complex>().cwiseProduct(fit - p.g)).squaredNorm();
}

Poles relocate_poles(const Problem& p, const FitOptions& options, int& iterations,
                     bool& converged) {
  Poles poles = starting_poles(p, options.modes);
  // Once the poles are nearly settled, keep those whose residue fit is best (with noise, late
  // steps can wander instead of converging).
  constexpr double kSettling = 1e-3;
  Poles best;
  double best_cost = std::numeric_limits<double>::infinity();
  iterations = 0;
  converged = false;
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    Poles next = relocation_step(poles, p);
    const double change = pole_change(next, poles);
    poles = std::move(next);
    iterations = iteration;
    converged = change < options.tolerance;
    if (change < kSettling || converged || iteration == options.max_iterations) {
      const double cost = weighted_cost(poles, fit_residues(poles, p, options.unity_dc_gain), p);
      if (std::isfinite(cost) && cost <= best_cost) {
        best_cost = cost;
        best = poles;
      }
    }
    if (options.progress) options.progress(0.5 * iteration / options.max_iterations);
    if (converged) break;
  }
  return best.empty() ? poles : best;
}

}  // namespace quell::detail
