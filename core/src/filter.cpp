// Forward filtering (Eq. 5) and its adjoint, one O(nx^2) step per sample.
#include "quell/filter.hpp"

#include "fixed_order.hpp"

namespace quell {

using detail::Fixed;
using detail::with_fixed_order;

Eigen::VectorXd simulate(const LinearSystem& g, const Eigen::VectorXd& u) {
  return with_fixed_order(g.order(), [&]<int N>() {
    const detail::Transition<N> A(g.A);
    const typename Fixed<N>::Vec B = g.B;
    const typename Fixed<N>::Row C = g.C;
    typename Fixed<N>::Vec s = Fixed<N>::Vec::Zero(g.order());
    Eigen::VectorXd y(u.size());
    for (Eigen::Index k = 0; k < u.size(); ++k) {
      y(k) = C.dot(s) + g.D * u(k);
      A.step(s, B, u(k));
    }
    return y;
  });
}

Eigen::VectorXd simulate_adjoint(const LinearSystem& g, const Eigen::VectorXd& y) {
  // z(k) = D y(k) + B^T mu(k),  mu(k) = sum_{l>k} (A^T)^(l-k-1) C^T y(l).
  return with_fixed_order(g.order(), [&]<int N>() {
    const detail::Transition<N> At(g.A.transpose());
    const typename Fixed<N>::Vec B = g.B;
    const typename Fixed<N>::Vec Ct = g.C.transpose();
    typename Fixed<N>::Vec mu = Fixed<N>::Vec::Zero(g.order());
    Eigen::VectorXd z(y.size());
    for (Eigen::Index k = y.size() - 1; k >= 0; --k) {
      z(k) = g.D * y(k) + B.dot(mu);
      At.step(mu, Ct, y(k));
    }
    return z;
  });
}

Eigen::MatrixXd filtered_basis_dense(const LinearSystem& g, const BandedMatrix& M) {
  const Eigen::MatrixXd dense = M.to_dense();
  Eigen::MatrixXd out(dense.rows(), dense.cols());
  for (Eigen::Index j = 0; j < dense.cols(); ++j) out.col(j) = simulate(g, dense.col(j));
  return out;
}

Eigen::VectorXd filtered_transpose_times(const LinearSystem& g, const BandedMatrix& M,
                                         const Eigen::VectorXd& y) {
  return M.transpose_times(simulate_adjoint(g, y));
}

}  // namespace quell
