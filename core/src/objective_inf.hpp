// The max-error objective (claim 9): min t s.t. -t <= e_k <= t at every sample, e = d - N~ p',
// with the job's limits as rows, by a dense primal-dual interior-point method (Mehrotra) in the
// null space of the initial conditions. Rows are screened: each round solves over a working set
// and adds the rows the round's point violates, so the Newton matrix is built from a few
// thousand rows, not 2 (E + 1) per signal. With a 2-norm part (objective.max_error_weight) the
// same method minimizes (1/(E+1)) (p'^T H p' - 2 b^T p') + w t^2.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "quell/bspline.hpp"
#include "quell/least_squares.hpp"

namespace quell::detail {

/// Rows lo <= M p' <= hi at every sample (one side may be missing); M banded or dense.
struct RowFamily {
  const BandedMatrix* banded = nullptr;
  const Eigen::MatrixXd* dense = nullptr;
  std::optional<double> lo, hi;
  std::string name;  ///< "limits.command.velocity (70.4)", for messages
};

struct MaxErrorProblem {
  const Eigen::MatrixXd* N_tilde = nullptr;  ///< (E+1) x n, filtered basis G N
  Eigen::VectorXd d;                         ///< x_d - u0
  EqualityConstraints eq;                    ///< Q p' = z (Eq. 11)
  std::vector<RowFamily> limits;
  const NormalEquations* l2 = nullptr;  ///< with max_weight: the 2-norm part (H, b)
  double max_weight = 0;                ///< w; unused without l2
  std::function<bool()> keep_going;     ///< asked every iteration; false cancels the solve
};

struct MaxErrorResult {
  bool converged = false;
  bool cancelled = false;  ///< keep_going said stop
  Eigen::VectorXd p;       ///< p'
  double t = 0;            ///< max |e_k| at p
  int iterations = 0;      ///< interior-point iterations over all rounds
  int rounds = 0;
  long working_rows = 0;  ///< rows in the last round's working set
  std::string message;
};

/// `start` must satisfy the equalities and every limit (the 2-norm solution under the same
/// limits): it sets the scale, the first working set and the origin of the search.
MaxErrorResult solve_max_error(const MaxErrorProblem& problem, const Eigen::VectorXd& start);

}  // namespace quell::detail
