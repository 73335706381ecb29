// Contour error against geometry with known distances; error and peak metrics.
#include <algorithm>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "quell/metrics.hpp"

namespace quell {
namespace {

TEST(ContourErrors, DistanceToACircleIsTheRadialOffset) {
  // Desired: a finely sampled circle of radius 10. Points at radius 10.3 lie 0.3 from it
  // (up to the chord sag 10 (1 - cos(pi/2000)) ~ 1.2e-5).
  const int n = 2001;
  Eigen::MatrixXd path(n, 2), pts(n, 2);
  for (int k = 0; k < n; ++k) {
    const double a = 2 * std::numbers::pi * k / (n - 1);
    path.row(k) << 10 * std::cos(a), 10 * std::sin(a);
    pts.row(k) << 10.3 * std::cos(a + 0.4), 10.3 * std::sin(a + 0.4);  // lagging in time too
  }
  const Eigen::VectorXd e = contour_errors(path, pts);
  EXPECT_LE((e.array() - 0.3).abs().maxCoeff(), 2e-5);
}

TEST(ContourErrors, FindsTheNearestSegmentFarAwayInTime) {
  // A figure that passes the origin twice: a point near the origin late in time whose
  // nearest path segment is from early in time.
  Eigen::MatrixXd path(5, 2);
  path << -1, 0, 1, 0, 1, 5, 0.05, 5, 0.05, -5;  // last leg passes 0.05 from the origin
  Eigen::MatrixXd pts(1, 2);
  pts << 0.0, 0.01;  // sample index 0 in time, nearest to segment 0 at distance 0.01
  EXPECT_NEAR(contour_errors(path, pts)(0), 0.01, 1e-15);
  Eigen::MatrixXd late(5, 2);
  late.setConstant(0.0);
  late.row(4) << 0.0, 0.01;
  EXPECT_NEAR(contour_errors(path, late)(4), 0.01, 1e-15);
}

/// The definition, by brute force over every segment (path rows are points, row-major copy).
double brute_force_contour_error(const std::vector<double>& path, int dims, const double* q) {
  const std::size_t n = path.size() / dims;
  double best2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double *a = &path[i * dims], *b = a + dims;
    double ab2 = 0, qa_ab = 0;
    for (int d = 0; d < dims; ++d)
      ab2 += (b[d] - a[d]) * (b[d] - a[d]), qa_ab += (q[d] - a[d]) * (b[d] - a[d]);
    const double t = ab2 > 0 ? std::clamp(qa_ab / ab2, 0.0, 1.0) : 0.0;
    double e2 = 0;
    for (int d = 0; d < dims; ++d) e2 += std::pow(q[d] - a[d] - t * (b[d] - a[d]), 2);
    best2 = std::min(best2, e2);
  }
  return std::sqrt(best2);
}

TEST(ContourErrors, EqualsTheBruteForceDistanceOnRandomSelfCrossingPaths) {
  // Lissajous-like paths that cross themselves, dwell at both ends, in 2, 3 and 5 axes; the
  // points lag in time, carry noise, and some jump next to a part of the path far away in
  // time (the tree search must find it, not the locally nearest segment).
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_int_distribution<int> pick(0, 1999);
  for (const int dims : {2, 3, 5}) {
    for (int trial = 0; trial < 3; ++trial) {
      const int n = 2000;
      Eigen::MatrixXd path(n, dims), pts(n, dims);
      for (int k = 0; k < n; ++k) {
        const double s = std::clamp((k - 200.0) / (n - 400.0), 0.0, 1.0);  // dwell at the ends
        for (int d = 0; d < dims; ++d)
          path(k, d) = 10 * std::sin(2 * std::numbers::pi * (d + 1 + trial) * s + d);
      }
      const double lag = 0.05 * (trial + 1);
      for (int k = 0; k < n; ++k) {
        const int source = k % 97 == 0 ? pick(rng) : std::max(0, k - 30);
        for (int d = 0; d < dims; ++d) pts(k, d) = path(source, d) + lag * noise(rng);
      }
      const Eigen::VectorXd e = contour_errors(path, pts);
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = path;
      const std::vector<double> flat(rows.data(), rows.data() + rows.size());
      for (int k = 0; k < n; ++k) {
        const Eigen::RowVectorXd q = pts.row(k);
        ASSERT_NEAR(e(k), brute_force_contour_error(flat, dims, q.data()), 1e-12)
            << dims << " axes, trial " << trial << ", point " << k;
      }
    }
  }
}

TEST(Metrics, RmsMaxAndFiniteDifferencePeaksOfAParabola) {
  Eigen::VectorXd e(4);
  e << 3, -4, 0, 0;
  EXPECT_DOUBLE_EQ(rms(e), 2.5);
  EXPECT_DOUBLE_EQ(max_abs(e), 4.0);
  // x = t^2 on [0, 1]: v peaks at 2, a = 2, jerk 0 (central differences are exact here).
  const double ts = 1e-3;
  Eigen::VectorXd x(1001);
  for (int k = 0; k <= 1000; ++k) x(k) = std::pow(k * ts, 2);
  const DerivativePeaks p = finite_difference_peaks(x, ts);
  EXPECT_NEAR(p.velocity, 2.0, 1e-9);
  EXPECT_NEAR(p.acceleration, 2.0, 1e-6);
  EXPECT_LE(p.jerk, 1e-2);
}

}  // namespace
}  // namespace quell
