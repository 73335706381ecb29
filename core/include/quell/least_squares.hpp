// Least squares on the filtered basis (Eq. 9, 12, 13) in normal-equation form.
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "quell/bspline.hpp"
#include "quell/plant.hpp"

namespace quell {

/// The objective ||y - N~ p||^2 + sum_r alpha_r^2 ||y_r - N~_r p||^2 = p^T H p - 2 b^T p + c.
struct NormalEquations {
  Eigen::MatrixXd H;  ///< (n+1) x (n+1), symmetric positive semidefinite
  Eigen::VectorXd b;  ///< n+1
  double c = 0;       ///< sum of the squared targets
};

/// One tracked signal: weight * (G N_r) p should match weight * target (Eq. 13; r = 0 is Eq. 9).
struct TrackingTerm {
  const BandedMatrix* basis = nullptr;  ///< N_r
  Eigen::VectorXd target;               ///< x_d (deviation form) or its r-th derivative
  double weight = 1.0;                  ///< alpha_r (1 for position)
};

NormalEquations build_normal_equations(const LinearSystem& plant,
                                       const std::vector<TrackingTerm>& terms);

/// b of the normal equations alone (one adjoint pass per term), for the structured path.
Eigen::VectorXd normal_right_hand_side(const LinearSystem& plant,
                                       const std::vector<TrackingTerm>& terms);

/// Equality constraints Q p = z (Eq. 11).
struct EqualityConstraints {
  Eigen::MatrixXd Q;  ///< c x (n+1)
  Eigen::VectorXd z;  ///< c
};

struct LeastSquaresSolution {
  Eigen::VectorXd p;       ///< minimizer
  Eigen::VectorXd lambda;  ///< Lagrange multipliers of Eq. 12
  double rcond = 0;        ///< reciprocal condition estimate of the Jacobi-scaled H
  bool ok = false;         ///< false when H is not numerically positive definite
};

/// Smallest reciprocal condition number accepted for the scaled normal matrix.
inline constexpr double kMinReciprocalCondition = 1e-14;

/// A factor of the Jacobi-scaled normal matrix D H D, D = diag(H)^-1/2, as the KKT and QP
/// solvers use it: dense (ScaledCholesky) or structured (structured_normal.hpp, long jobs).
class NormalSolver {
 public:
  virtual ~NormalSolver() = default;
  virtual const Eigen::VectorXd& scaling() const = 0;  ///< the diagonal of D
  /// x <- (D H D)^-1 x.
  virtual void solve_scaled_in_place(Eigen::Ref<Eigen::VectorXd> x) const = 0;
  /// X <- (D H D)^-1 X, column by column unless the factor has a blocked solve.
  virtual void solve_scaled_columns_in_place(Eigen::MatrixXd& X) const {
    for (Eigen::Index j = 0; j < X.cols(); ++j) solve_scaled_in_place(X.col(j));
  }
};

/// Cholesky factor of the Jacobi-scaled normal matrix D H D, D = diag(H)^-1/2: boundary
/// columns have short supports and much smaller norms than interior ones.
struct ScaledCholesky final : NormalSolver {
  Eigen::VectorXd d;                ///< the diagonal of D
  Eigen::LLT<Eigen::MatrixXd> llt;  ///< of D H D
  double rcond = 0;                 ///< reciprocal condition estimate of D H D
  bool ok = false;                  ///< positive definite with rcond >= kMinReciprocalCondition
  explicit ScaledCholesky(const Eigen::MatrixXd& H);
  const Eigen::VectorXd& scaling() const override { return d; }
  void solve_scaled_in_place(Eigen::Ref<Eigen::VectorXd> x) const override { llt.solveInPlace(x); }
  /// Eigen's blocked multi-column solve: the rounding of the solves before this interface.
  void solve_scaled_columns_in_place(Eigen::MatrixXd& X) const override { llt.solveInPlace(X); }
};

/// Solves the KKT system of Eq. 12 by the range-space method: a Cholesky factor of the
/// Jacobi-scaled H (checked by its condition estimate) and a small Schur complement for lambda.
LeastSquaresSolution solve_equality_constrained(const NormalEquations& ne,
                                                const EqualityConstraints& eq);

/// The same with H given by its factor (`factor` must be ok); rcond is left to the caller.
LeastSquaresSolution solve_equality_constrained(const NormalSolver& factor,
                                                const Eigen::VectorXd& b,
                                                const EqualityConstraints& eq);

}  // namespace quell
