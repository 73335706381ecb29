// The window QP's violated-row search (core/src/window_solver.hpp, internal): it evaluates
// only the knot-span groups whose drift bound can beat the worst excess found, so it is checked
// here against a plain scan of every row, over sequences of points like a QP's iterates.
#include <random>

#include <gtest/gtest.h>

#include "window_solver.hpp"

namespace quell::detail {
namespace {

/// A random banded limit over `len` samples on `nf` free columns, `width` wide, in groups of
/// random length whose first column rises (like a window's command-limit rows).
BandRows random_band(std::mt19937& rng, long len, long nf, long width) {
  std::normal_distribution<double> normal;
  std::uniform_int_distribution<long> span(1, 60);
  BandRows b;
  b.values.resize(len, width);
  for (long k = 0; k < len; ++k)
    for (long i = 0; i < width; ++i) b.values(k, i) = normal(rng);
  b.first.assign(len, 0);
  long first = 0;
  for (long k = 0; k < len;) {
    const long count = std::min(span(rng), len - k);
    b.groups.push_back({k, count, first});
    for (long j = k; j < k + count; ++j) b.first[j] = first;
    k += count;
    first = std::min(first + 1, nf - width);
  }
  b.group_bound.resize(width, static_cast<Eigen::Index>(b.groups.size()));
  for (std::size_t g = 0; g < b.groups.size(); ++g)
    b.group_bound.col(static_cast<Eigen::Index>(g)) =
        b.values.middleRows(b.groups[g].begin, b.groups[g].count)
            .cwiseAbs()
            .colwise()
            .maxCoeff()
            .transpose();
  return b;
}

/// Every row through constraint_into: the largest relative excess and its id, or -1.
long full_scan(WindowLimits& oracle, const Eigen::VectorXd& p, long rows, double tol,
               const std::vector<double>& limits) {
  long worst_id = -1;
  double worst = tol;
  Eigen::VectorXd a(p.size());
  for (long id = 0; id < rows; ++id) {
    double c = 0;
    oracle.constraint_into(id, a, c);  // a p >= c, c = -L -/+ offset
    const double limit = limits[oracle.limit_of(id)];
    const double excess = (c - a.dot(p)) / limit;
    if (excess > worst) worst = excess, worst_id = id;
  }
  return worst_id;
}

TEST(WindowLimits, BoundedGroupSearchFindsTheRowAFullScanFinds) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  const long len = 700, nf = 15, width = 6;
  int violated = 0, clean = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const BandRows velocity = random_band(rng, len, nf, width);
    const BandRows accel = random_band(rng, len, nf, width);
    Eigen::MatrixXd output(len, nf);  // a dense (output-limit) row set too, in some trials
    for (long k = 0; k < len; ++k)
      for (long j = 0; j < nf; ++j) output(k, j) = 0.3 * normal(rng);
    Eigen::VectorXd off_v(len), off_a(len), off_o(len);
    for (long k = 0; k < len; ++k)
      off_v(k) = normal(rng), off_a(k) = normal(rng), off_o(k) = normal(rng);
    const bool dense = trial % 2 == 1;
    const std::vector<double> limits = {6.0, 7.0, 5.0};
    WindowLimits oracle;
    oracle.reset(0, len, 1e-4);
    oracle.set_free(nf);
    oracle.add({"limits.command.velocity", limits[0], &velocity, nullptr, &off_v});
    oracle.add({"limits.command.acceleration", limits[1], &accel, nullptr, &off_a});
    if (dense) oracle.add({"limits.output.velocity", limits[2], nullptr, &output, &off_o});
    const long rows = static_cast<long>(oracle.size()) * 2 * len;
    // Iterates that shrink towards feasibility with steps of every size, as in a dual
    // active-set solve: the search keeps its group bounds from one call to the next.
    Eigen::VectorXd p(nf);
    for (long j = 0; j < nf; ++j) p(j) = 2 * normal(rng);
    for (int step = 0; step < 60; ++step) {
      const double size = std::pow(10.0, -4.0 * (step % 5) / 4);
      for (long j = 0; j < nf; ++j) p(j) = (step % 7 == 6 ? 0.5 : 0.97) * p(j) + size * normal(rng);
      const long expected = full_scan(oracle, p, rows, 1e-9, limits);
      const long found = oracle.most_violated(p, 1e-9);
      ASSERT_EQ(found, expected) << "trial " << trial << " step " << step;
      (found < 0 ? clean : violated) += 1;
    }
  }
  EXPECT_GT(violated, 100);  // both outcomes were exercised
  EXPECT_GT(clean, 10);
}

}  // namespace
}  // namespace quell::detail
