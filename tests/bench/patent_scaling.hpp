// Scaling of FBS with trajectory length and control points (bench_patent, table 4): each case
// runs in a child process (this program re-executed with --child), so that its peak resident
// memory is its own (the child's VmHWM after exec) and a case that runs too long can be stopped.
#pragma once

#include <string>
#include <vector>

namespace quell::bench {

struct ScalingCase {
  long samples = 0;
  double knot_spacing_samples = 200;
  long window_samples = 0;  ///< 0: full look-ahead
  long commit_samples = 0;
  double velocity_limit = 0;  ///< command limits, mm/s and mm/s^2; 0: none
  double acceleration_limit = 0;
};

struct ScalingResult {
  ScalingCase c;
  bool ok = false;
  std::string message;  ///< why not ok (solver status, timeout, signal)
  int control_points = 0;
  double cpu_ms = 0;       ///< process CPU time of compensate() (basis, solve, metrics)
  double solve_ms = 0;     ///< solver.solve_ms, wall
  double base_rss_mb = 0;  ///< the child's peak RSS (VmHWM) before building the job, MB
  double peak_rss_mb = 0;  ///< the child's peak RSS (VmHWM) after the solve, MB
  int iterations = 0;      ///< solver.iterations (QP iterations with limits)
};

/// The child's side: builds the one-axis butterfly job of `c` (seed X plant, degree 5, the
/// case's command limits), compensates it once and prints one line for the parent. Returns the
/// exit code.
int run_scaling_child(const ScalingCase& c);

/// The parent's side: runs `c` in a child (`self` is this program's path), killed after
/// `timeout_s` seconds.
ScalingResult run_scaling_case(const std::string& self, const ScalingCase& c, int timeout_s);

}  // namespace quell::bench
