// Maximum-likelihood refinement of a vector fit: minimize sum_k w_k^2 |G(x_k) - G_k|^2 over
// the poles, with the residues eliminated (variable projection, Golub and Pereyra 1973, with
// Kaufman's Jacobian) and Levenberg-Marquardt damping. Vector fitting's fixed point is close to
// but not at this minimum when the data are noisy; the low-frequency gain, which FBS is most
// sensitive to, is what improves.
#include <cmath>

#include "identify_detail.hpp"

namespace quell::detail {
namespace {

constexpr int kMaxSteps = 100;
constexpr double kMinRelativeDecrease = 1e-12;

// d(sum_n c_n phi_n(x_k)) / d(pole parameters), weighted: columns (Re a, Im a) per pair and
// (a) per real pole. For a pair with r = c_1 + j c_2:
// d/dRe a = r/(x - a)^2 + r*/(x - a*)^2, d/dIm a = j r/(x - a)^2 - j r*/(x - a*)^2.
Eigen::MatrixXcd pole_jacobian(const Poles& poles, const Eigen::VectorXd& c, const Problem& p) {
  const Eigen::Index K = static_cast<Eigen::Index>(p.x.size());
  Eigen::MatrixXcd J(K, column_count(poles));
  const Complex j(0, 1);
  Eigen::Index col = 0;
  for (const Complex& a : poles) {
    if (is_pair(a)) {
      const Complex r(c(col), c(col + 1));
      for (Eigen::Index k = 0; k < K; ++k) {
        const Complex u = reciprocal(p.x[k] - a);
        const Complex v = reciprocal(p.x[k] - std::conj(a));
        J(k, col) = p.w(k) * (r * u * u + std::conj(r) * v * v);
        J(k, col + 1) = p.w(k) * (j * r * u * u - j * std::conj(r) * v * v);
      }
      col += 2;
    } else {
      for (Eigen::Index k = 0; k < K; ++k) {
        const Complex u = reciprocal(p.x[k] - a);
        J(k, col) = p.w(k) * c(col) * u * u;
      }
      col += 1;
    }
  }
  return J;
}

// With the unity-DC-gain constraint the residues solve min |B c - b| subject to g^T c = 1, where
// g = Phi(dc) moves with the poles: projecting the unconstrained basis (Kaufman) alone gives a
// wrong direction. The constraint is the limit of a data row of infinite weight, G(dc) = 1 with
// weight mu: Kaufman's Jacobian of that augmented problem, with mu far above the data rows,
// is the constrained one (the row goes first, so the Householder QR stays accurate).
Problem with_dc_row(const Problem& p) {
  Problem q = p;
  q.x.insert(q.x.begin(), p.dc_point());
  const Eigen::Index K = p.g.size();
  q.g.resize(K + 1);
  q.g << Complex(1, 0), p.g;
  q.w.resize(K + 1);
  q.w << 1e6 * p.w.cwiseProduct(p.g.cwiseAbs()).maxCoeff(), p.w;
  return q;
}

// Kaufman's Jacobian of the weighted residual: the pole derivatives projected onto the
// complement of the weighted basis' range.
Eigen::MatrixXd projected_jacobian(const Poles& poles, const Eigen::VectorXd& c, const Problem& p) {
  const Eigen::MatrixXd B = stack(Eigen::MatrixXcd(p.w.asDiagonal() * basis(poles, p.x)));
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(B);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(B.rows(), B.cols());
  Eigen::MatrixXd J = stack(pole_jacobian(poles, c, p));
  J -= Q * (Q.transpose() * J);
  return J;
}

// poles + delta, or false when the step leaves the stable region or changes a pole's kind.
bool step_poles(const Poles& poles, const Eigen::VectorXd& delta, bool discrete, Poles& out) {
  out.clear();
  Eigen::Index col = 0;
  for (const Complex& a : poles) {
    Complex next = a;
    if (is_pair(a)) {
      next += Complex(delta(col), delta(col + 1));
      col += 2;
      if (!(next.imag() > 0)) return false;
    } else {
      next += delta(col);
      col += 1;
    }
    if (stabilized(next, discrete) != next) return false;
    out.push_back(next);
  }
  return true;
}

}  // namespace

int refine(Poles& poles, Eigen::VectorXd& c, const Problem& p, bool unity_dc_gain,
           const std::function<void(double)>& progress) {
  double cost = weighted_cost(poles, c, p);
  double lambda = 1e-3;
  int accepted = 0;
  Poles trial;
  const Problem augmented = unity_dc_gain ? with_dc_row(p) : Problem{};
  for (int step = 0; step < kMaxSteps && lambda < 1e10; ++step) {
    // Residual (its constraint row, if any, is 0) and Jacobian.
    const Problem& q = unity_dc_gain ? augmented : p;
    const Eigen::VectorXd r = stack(Eigen::VectorXcd(
        q.w.cast<Complex>().cwiseProduct(basis(poles, q.x) * c.cast<Complex>() - q.g)));
    const Eigen::MatrixXd J = projected_jacobian(poles, c, q);
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd Jtr = J.transpose() * r;
    bool improved = false;
    while (lambda < 1e10) {
      Eigen::MatrixXd H = JtJ;
      H.diagonal() += lambda * JtJ.diagonal().cwiseMax(1e-300);
      const Eigen::VectorXd delta = H.ldlt().solve(-Jtr);
      if (delta.allFinite() && step_poles(poles, delta, p.discrete, trial)) {
        const Eigen::VectorXd trial_c = fit_residues(trial, p, unity_dc_gain);
        const double trial_cost = weighted_cost(trial, trial_c, p);
        if (std::isfinite(trial_cost) && trial_cost < cost) {
          const double decrease = (cost - trial_cost) / cost;
          poles = trial;
          c = trial_c;
          cost = trial_cost;
          lambda = std::max(lambda / 10, 1e-12);
          ++accepted;
          improved = decrease > kMinRelativeDecrease;
          break;
        }
      }
      lambda *= 10;
    }
    if (progress) progress(static_cast<double>(step + 1) / kMaxSteps);
    if (!improved) break;
  }
  return accepted;
}

}  // namespace quell::detail
