// The joint FBS solve of a coupled axis group (claim 11), called from compensate().
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "quell/bspline.hpp"
#include "quell/job.hpp"

namespace quell::detail {

/// Index of the coupled group that holds job.axes[axis], or -1.
int coupled_group_of(const CompensationJob& job, std::size_t axis);

/// The "coupled" checks (names, sizes, plants, what the joint solve does not support); the
/// per-axis checks of validate() come first and skip the plant of a grouped axis.
void validate_coupled(const CompensationJob& job);

struct CoupledSolve {
  SolverStatus status = SolverStatus::kIllConditioned;
  std::string message;
  int iterations = 0;
  double rcond = 0;
  std::vector<AxisResult> axes;  ///< in the group's order
  CoupledGroupResult group;
};

/// `desired[j]`: axis j's desired with the settle hold; `initial[j]`: its command derivatives
/// 0..k at t = 0 (Eq. 11, absolute). Minimizes sum_i ||x_d,i - u0_i - sum_j G_ij N p'_j||^2
/// (plus Eq. 13's weighted derivative terms) over all axes' control points at once, or window
/// by window with limited look-ahead (`progress` between windows, false cancels).
CoupledSolve solve_coupled_group(const CompensationJob& job, std::size_t group,
                                 const Spline& spline, const SampledBasis& basis,
                                 const std::vector<Eigen::VectorXd>& desired,
                                 const std::vector<Eigen::VectorXd>& initial,
                                 const std::function<bool(double)>& progress = {});

/// Peak bytes of the joint solves (normal matrix, dense filtered rows of output limits, coupling
/// series) over the groups, for estimate_memory.
double coupled_memory_bytes(const CompensationJob& job, double samples, double control_points);

}  // namespace quell::detail
