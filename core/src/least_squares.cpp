// Normal equations from the structured Gramian, and the KKT solve of Eq. 12.
#include "quell/least_squares.hpp"

#include <utility>

#include "quell/filter.hpp"

namespace quell {

NormalEquations build_normal_equations(const LinearSystem& plant,
                                       const std::vector<TrackingTerm>& terms) {
  NormalEquations ne;
  const int n = terms.front().basis->cols;
  ne.b = Eigen::VectorXd::Zero(n);
  for (const TrackingTerm& t : terms) {
    if (t.weight == 0.0) continue;
    const double w2 = t.weight * t.weight;
    Eigen::MatrixXd gram = filtered_gram(plant, *t.basis);
    // The first term takes the Gramian's storage: H is n x n (2 MB at n = 505) of fresh memory.
    if (ne.H.size() == 0) {
      ne.H = std::move(gram);
      if (w2 != 1.0) ne.H *= w2;
    } else {
      ne.H += w2 * gram;
    }
    ne.b += w2 * filtered_transpose_times(plant, *t.basis, t.target);
    ne.c += w2 * t.target.squaredNorm();
  }
  if (ne.H.size() == 0) ne.H = Eigen::MatrixXd::Zero(n, n);
  return ne;
}

Eigen::VectorXd normal_right_hand_side(const LinearSystem& plant,
                                       const std::vector<TrackingTerm>& terms) {
  Eigen::VectorXd b = Eigen::VectorXd::Zero(terms.front().basis->cols);
  for (const TrackingTerm& t : terms)
    if (t.weight != 0.0)
      b += t.weight * t.weight * filtered_transpose_times(plant, *t.basis, t.target);
  return b;
}

ScaledCholesky::ScaledCholesky(const Eigen::MatrixXd& H) : d(H.rows()) {
  for (Eigen::Index i = 0; i < H.rows(); ++i) d(i) = H(i, i) > 0 ? 1.0 / std::sqrt(H(i, i)) : 1.0;
  llt.compute(d.asDiagonal() * H * d.asDiagonal());
  if (llt.info() != Eigen::Success) return;
  rcond = llt.rcond();
  ok = rcond >= kMinReciprocalCondition;
}

LeastSquaresSolution solve_equality_constrained(const NormalEquations& ne,
                                                const EqualityConstraints& eq) {
  const ScaledCholesky f(ne.H);
  if (!f.ok) {
    LeastSquaresSolution out;
    out.rcond = f.rcond;
    return out;
  }
  LeastSquaresSolution out = solve_equality_constrained(f, ne.b, eq);
  out.rcond = f.rcond;
  return out;
}

LeastSquaresSolution solve_equality_constrained(const NormalSolver& factor,
                                                const Eigen::VectorXd& b,
                                                const EqualityConstraints& eq) {
  LeastSquaresSolution out;
  const Eigen::VectorXd& d = factor.scaling();
  // H^-1 v = D Hs^-1 D v.
  auto solve = [&](const Eigen::MatrixXd& v) -> Eigen::MatrixXd {
    Eigen::MatrixXd x = d.asDiagonal() * v;
    factor.solve_scaled_columns_in_place(x);
    return d.asDiagonal() * x;
  };
  const Eigen::VectorXd p0 = solve(b);
  if (eq.Q.rows() == 0) {
    out.p = p0;
    out.lambda.resize(0);
  } else {
    // Eq. 12: H p + Q^T lambda = b, Q p = z  =>  (Q H^-1 Q^T) lambda = Q H^-1 b - z.
    // Rows scaled to unit norm first: position and acceleration rows differ by ~1e5.
    const Eigen::VectorXd row_scale = eq.Q.rowwise().norm().cwiseInverse();
    const Eigen::MatrixXd Q = row_scale.asDiagonal() * eq.Q;
    const Eigen::VectorXd z = row_scale.cwiseProduct(eq.z);
    const Eigen::MatrixXd HiQt = solve(Q.transpose());
    Eigen::FullPivLU<Eigen::MatrixXd> lu(Q * HiQt);
    if (!lu.isInvertible()) return out;
    const Eigen::VectorXd lambda = lu.solve(Q * p0 - z);
    out.p = p0 - HiQt * lambda;
    out.lambda = row_scale.cwiseProduct(lambda);
  }
  out.ok = out.p.allFinite();
  return out;
}

}  // namespace quell
