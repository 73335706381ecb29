// Limited look-ahead FBS (claim 2): window-by-window solves that commit the leading
// coefficients and carry the exact plant state, so any trajectory length runs in O(E) time.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Dense>

#include "quell/job.hpp"
#include "quell/plant.hpp"
#include "quell/qp.hpp"

namespace quell {

/// The basis columns seen by the window solver: column j is non-zero on [start(j), end(j)).
class ColumnSource {
 public:
  virtual ~ColumnSource() = default;
  virtual long start(long j) const = 0;
  virtual long end(long j) const = 0;
  /// d^r/dt^r of column j at sample k (units 1/s^r); 0 outside the support.
  virtual double value(int r, long k, long j) const = 0;
  /// Columns with equal non-zero shape ids are exact shifts of each other (uniform interior
  /// B-splines on an integer knot spacing); 0 means unique. Lets windows reuse matrices.
  virtual long shape(long j) const = 0;
  virtual int degree() const = 0;
  /// The first of the degree + 1 columns that may be non-zero at sample k.
  virtual long first_column(long k) const = 0;
  /// sum of value(r, k, j) * p[j - first] over j in [first, last): one sample of the spline,
  /// for emitting commands (a source with direct access to its tables overrides it).
  virtual double combine(int r, long k, long first, long last, const double* p) const {
    double u = 0;
    for (long j = first; j < last; ++j) u += value(r, k, j) * p[j - first];
    return u;
  }
};

/// One signal the window solver filters: order r of the command through the plant.
struct WindowSignal {
  int order = 0;                       ///< r: 0 position, 1 velocity, ...
  double weight = 0;                   ///< tracking weight alpha_r (1 for position; 0: limits only)
  std::optional<double> output_limit;  ///< |N~_r p| <= L_r on this signal
};

struct WindowSettings {
  long window_samples = 0;  ///< W
  long commit_samples = 0;  ///< B <= W: commit columns whose support ends in the first B
  /// Start each window's limit QP from the previous window's active limits (same optimum,
  /// fewer iterations); false: every window starts cold.
  bool warm_start = true;
};

struct WindowStats {
  long windows = 0;
  long cached_windows = 0;  ///< windows that reused the filtered basis of an earlier one
  int qp_iterations = 0;
  long warm_started_windows = 0;  ///< limit QPs started from a guessed active set
};

/// Solves one axis window by window. Targets are per signal, full length (deviation form);
/// `initial` holds Q p = z rows over the first columns (values at sample 0, orders 0..c-1).
/// Returns the coefficient vector (deviation form) or a status with a message.
struct WindowedResult {
  SolverStatus status = SolverStatus::kOptimal;
  std::string message;
  Eigen::VectorXd p;
  WindowStats stats;
};

WindowedResult solve_windowed(const LinearSystem& plant, const ColumnSource& columns,
                              long column_count, const std::vector<WindowSignal>& signals,
                              const std::vector<Eigen::VectorXd>& targets,
                              const Eigen::VectorXd& initial_values,
                              const DerivativeLimits& command_limits,
                              const WindowSettings& settings, double sample_time_s,
                              const std::function<bool(double)>& progress = {});

/// ColumnSource over a sampled banded basis (batch jobs).
class SampledColumns : public ColumnSource {
 public:
  SampledColumns(const SampledBasis& basis, const Spline& spline);
  long start(long j) const override { return start_[j]; }
  long end(long j) const override { return end_[j]; }
  double value(int r, long k, long j) const override;
  long shape(long j) const override { return shape_[j]; }
  int degree() const override { return degree_; }
  long first_column(long k) const override { return basis_.N(0).first_col[k]; }

 private:
  const SampledBasis& basis_;
  int degree_;
  std::vector<long> start_, end_, shape_;
};

}  // namespace quell
