// Command limits |N_r p| <= L_r of a long full look-ahead job by a primal-dual interior-point
// method (Mehrotra predictor-corrector) on the stage-form factor: each limit row touches the
// control points of one knot span, so the barrier Hessian A^T D A adds to the stage blocks and
// every Newton step is one O(n) refactorization. The dual active-set QP (qp.cpp) needs a dense
// n x q block and a step per active row, O(n q^2) with q growing with the trajectory.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "quell/bspline.hpp"
#include "quell/least_squares.hpp"
#include "structured_normal.hpp"

namespace quell::detail {

/// Control points from which compensate() takes the interior-point method for command limits
/// on the stage form (below it the dual active set is faster; tests/bench/README.md). A test
/// or benchmark may move it.
int& ipm_min_control_points();

struct BandLimit {
  const BandedMatrix* Nr = nullptr;  ///< N_r, same row layout as the factor's stages
  double value = 0;                  ///< L_r > 0
};

struct IpmResult {
  bool converged = false;
  bool cancelled = false;
  Eigen::VectorXd p;
  int iterations = 0;
  double worst_ratio = 0;  ///< max |N_r p| / L_r at p (<= 1 when converged)
};

/// minimize p^T H p - 2 b^T p subject to Q p = z and |N_r p| <= L_r at every sample. `factor`
/// must be ok; it is refactored with barrier terms (and left so). Converged means every limit
/// holds and the duality gap is below 1e-10 of the objective's scale.
IpmResult solve_band_limits_ipm(StructuredNormal& factor, const Eigen::VectorXd& b,
                                const EqualityConstraints& eq, const std::vector<BandLimit>& limits,
                                const std::function<bool(double)>& progress = {});

}  // namespace quell::detail
