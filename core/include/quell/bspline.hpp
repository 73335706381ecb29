// B-spline and NURBS bases sampled in time (Eq. 2-4, 7), stored banded.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Dense>

namespace quell {

/// C2 spline search (claim 8): "control_points": "auto" scans counts, "knots": "adaptive"
/// refines the knot vector; quell/spline_search.hpp has the rules and the report.
struct SplineSearchSpec {
  enum class Mode { kControlPoints, kAdaptiveKnots };
  Mode mode = Mode::kControlPoints;
  std::optional<double> target_rms;  ///< worst-axis RMS tracking error to reach, position units
  std::optional<int> min_control_points;  ///< auto: first count scanned (default degree + 1)
  std::optional<int> max_control_points;  ///< auto: last count scanned; adaptive: the knot budget
};

/// How the job describes its spline (C2 "spline"). Exactly one of control_points,
/// knot_spacing_samples or knots decides the knot vector; with none, one control point per
/// 200 samples.
struct SplineSpec {
  int degree = 5;                              ///< m, 1..9
  std::optional<int> control_points;           ///< n + 1, uniform clamped knots (Eq. 4)
  std::optional<double> knot_spacing_samples;  ///< uniform interior knot spacing, samples
  std::vector<double> knots;                   ///< explicit clamped knot vector, n + m + 2 values
  std::vector<double> weights;                 ///< NURBS weights, n + 1 values > 0 (empty: 1)
  /// Set: the count (or the knots) is searched; adaptive knots start from control_points.
  std::optional<SplineSearchSpec> search;
};

inline constexpr int kDefaultSamplesPerControlPoint = 200;

/// A validated clamped spline on the normalized parameter xi in [0, 1].
struct Spline {
  int degree = 5;
  std::vector<double> knots;    ///< g_0 .. g_{n+m+1}, normalized to [0, 1]
  std::vector<double> weights;  ///< empty for a non-rational B-spline

  int control_points() const { return static_cast<int>(knots.size()) - degree - 1; }
};

/// Uniform clamped knot vector of Eq. 4 for n + 1 = control_points.
std::vector<double> uniform_clamped_knots(int degree, int control_points);

/// Builds and validates the spline for a trajectory of `samples` samples (E + 1). Throws
/// InvalidInput with fields "degree", "control_points", "knot_spacing_samples", "knots[i]",
/// "weights[i]" (relative to the spline object).
Spline make_spline(const SplineSpec& spec, int samples);

/// A (rows x cols) matrix whose row k holds degree + 1 consecutive entries starting at column
/// first_col[k]; everything else is zero. This is N (or N_r) of Eq. 2 / Eq. 7.
struct BandedMatrix {
  int cols = 0;
  int width = 0;               ///< entries per row (degree + 1)
  std::vector<int> first_col;  ///< one per row, non-decreasing
  /// rows x width, row-major: a row's entries are contiguous.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> values;

  int rows() const { return static_cast<int>(first_col.size()); }
  Eigen::VectorXd operator*(const Eigen::VectorXd& p) const;        ///< N p
  Eigen::VectorXd transpose_times(const Eigen::VectorXd& y) const;  ///< N^T y
  Eigen::MatrixXd to_dense() const;                                 ///< for tests only
};

/// The sampled basis and its time derivatives: derivatives[r] is N_r of Eq. 7 in units of
/// 1/s^r, with derivatives[0] = N. Samples are t_k = k Ts, k = 0..E, xi_k = k / E.
struct SampledBasis {
  std::vector<BandedMatrix> derivatives;
  double duration_s = 0;  ///< E Ts

  const BandedMatrix& N(int r = 0) const { return derivatives.at(r); }
};

/// Evaluates the (rational) basis and derivatives up to `max_derivative` at `samples` samples.
SampledBasis sample_basis(const Spline& spline, int samples, double sample_time_s,
                          int max_derivative);

/// max over the samples of |d^r/dt^r (N p)| for r = 1..max_derivative (element r - 1), without
/// sampling the basis: the same values as max |N_r p| of `sample_basis` up to rounding, with no
/// O(E) memory; O(m) per sample and derivative (rational splines: one basis evaluation per
/// sample).
std::vector<double> command_derivative_peaks(const Spline& spline, const Eigen::VectorXd& p,
                                             int samples, double sample_time_s, int max_derivative);

/// Basis values and derivatives (w.r.t. xi) of the spline at one parameter value, for the
/// columns first..first+degree: ders(r, i). Exposed for tests and the streaming solver.
struct BasisPoint {
  int first = 0;
  Eigen::MatrixXd ders;  ///< (max_derivative + 1) x (degree + 1)
};
BasisPoint evaluate_basis(const Spline& spline, double xi, int max_derivative);

}  // namespace quell
