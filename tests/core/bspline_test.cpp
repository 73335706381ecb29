// B-spline laws (partition of unity, derivatives, Eq. 10) and validation messages.
#include <gtest/gtest.h>

#include "huge_pages.hpp"
#include "quell/bspline.hpp"
#include "quell/error.hpp"

namespace quell {
namespace {

constexpr double kTs = 1e-3;

std::vector<SplineSpec> representative_specs() {
  return {
      {.degree = 5, .control_points = 51},
      {.degree = 3, .knot_spacing_samples = 37.5},
      {.degree = 3, .knots = {0, 0, 0, 0, 0.1, 0.15, 0.4, 0.4, 0.7, 1, 1, 1, 1}},
      {.degree = 3,
       .knots = {0, 0, 0, 0, 0.1, 0.15, 0.4, 0.4, 0.7, 1, 1, 1, 1},
       .weights = {1, 2, 0.5, 1, 1.5, 1, 0.8, 1, 1.2}},
  };
}

TEST(SampledBasis, PartitionOfUnityForPolynomialAndRationalBases) {
  for (const SplineSpec& spec : representative_specs()) {
    const Spline s = make_spline(spec, 1001);
    const SampledBasis b = sample_basis(s, 1001, kTs, 3);
    const Eigen::VectorXd ones = Eigen::VectorXd::Ones(s.control_points());
    EXPECT_LE(((b.N(0) * ones).array() - 1.0).abs().maxCoeff(), 1e-13);
    // Derivatives of a constant vanish (time units).
    for (int r = 1; r <= 3; ++r) EXPECT_LE((b.N(r) * ones).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(SampledBasis, DerivativesMatchCentralFiniteDifferences) {
  for (const SplineSpec& spec : representative_specs()) {
    const int samples = 4001;
    const double ts = 2.5e-4;  // fine grid so that the O(h^2) difference error is small
    const Spline s = make_spline(spec, samples);
    const SampledBasis b = sample_basis(s, samples, ts, 3);
    Eigen::VectorXd p = Eigen::VectorXd::LinSpaced(s.control_points(), -1, 2);
    for (int i = 0; i < p.size(); ++i) p(i) += std::sin(1.7 * i);
    for (int r = 1; r <= 3; ++r) {
      const Eigen::VectorXd lower = b.N(r - 1) * p, upper = b.N(r) * p;
      double worst = 0, scale = upper.cwiseAbs().maxCoeff();
      for (int k = 1; k + 1 < samples; ++k) {
        // Skip samples next to knots: derivatives of order >= degree - multiplicity jump there.
        const double fd = (lower(k + 1) - lower(k - 1)) / (2 * ts);
        if (std::abs(fd - upper(k)) > 1e-3 * scale) {
          const double xi = static_cast<double>(k) / (samples - 1);
          bool near_knot = false;
          for (double g : s.knots) near_knot = near_knot || std::abs(g - xi) <= 1.5 / (samples - 1);
          if (near_knot) continue;
        }
        worst = std::max(worst, std::abs(fd - upper(k)));
      }
      EXPECT_LE(worst, 1e-3 * scale) << "derivative " << r;
    }
  }
}

TEST(SampledBasis, FirstDerivativeAtStartIsEquation10) {
  // Eq. 10: x'(xi_0) = m (n - m + 1) (p_1 - p_0), in units of xi; times 1/T for time units.
  const int m = 5, n1 = 51, samples = 10001;
  const double ts = 1e-4, T = (samples - 1) * ts;
  const Spline s = make_spline({.degree = m, .control_points = n1}, samples);
  const SampledBasis b = sample_basis(s, samples, ts, 1);
  const double expected = m * (n1 - 1 - m + 1) / T;
  EXPECT_NEAR(b.N(1).values(0, 0), -expected, 1e-9 * expected);
  EXPECT_NEAR(b.N(1).values(0, 1), expected, 1e-9 * expected);
}

TEST(SampledBasis, StoredBandedWithDegreePlusOneEntriesPerRow) {
  const Spline s = make_spline({.degree = 5, .control_points = 505}, 100001);
  const SampledBasis b = sample_basis(s, 100001, 1e-5, 0);
  EXPECT_EQ(b.N(0).values.cols(), 6);
  EXPECT_EQ(b.N(0).rows(), 100001);
  EXPECT_EQ(b.N(0).first_col.back(), 505 - 6);
}

TEST(UniformKnots, FollowEquation4) {
  const auto g = uniform_clamped_knots(3, 7);  // n = 6: interior (k - 3) / 4 for k = 4..6
  const std::vector<double> expected{0, 0, 0, 0, 0.25, 0.5, 0.75, 1, 1, 1, 1};
  ASSERT_EQ(g.size(), expected.size());
  for (std::size_t i = 0; i < g.size(); ++i) EXPECT_DOUBLE_EQ(g[i], expected[i]);
}

TEST(MakeSpline, DefaultIsOneControlPointPer200Samples) {
  EXPECT_EQ(make_spline({}, 10001).control_points(), 50);
  EXPECT_EQ(make_spline({}, 100).control_points(), 6);  // never fewer than degree + 1
}

TEST(MakeSpline, KnotSpacingGivesSpansPlusDegreeControlPoints) {
  // 10^5 samples spaced 200: 500 spans, 505 control points (issue 2's sizing).
  EXPECT_EQ(make_spline({.degree = 5, .knot_spacing_samples = 200}, 100001).control_points(), 505);
}

void expect_invalid(const SplineSpec& spec, int samples, const std::string& field,
                    const std::string& fragment) {
  try {
    make_spline(spec, samples);
    ADD_FAILURE() << "accepted; expected an error on " << field;
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(MakeSpline, RejectsEachInvalidClassWithItsField) {
  expect_invalid({.degree = 0}, 100, "degree", "from 1 to 9");
  expect_invalid({.degree = 12}, 100, "degree", "from 1 to 9");
  expect_invalid({.degree = 5, .control_points = 4}, 100, "control_points", "at least degree + 1");
  expect_invalid({.degree = 3, .control_points = 101}, 100, "control_points", "must not exceed");
  expect_invalid({.degree = 3, .knot_spacing_samples = -2}, 100, "knot_spacing_samples", "> 0");
  expect_invalid({.degree = 1, .knots = {0, 0, 0.5, 0.4, 1, 1}}, 100, "knots[3]", "non-decreasing");
  expect_invalid({.degree = 2, .knots = {0, 0.1, 0, 0.5, 1, 1, 1}}, 100, "knots[2]",
                 "must be non-decreasing");
  expect_invalid({.degree = 2, .knots = {0, 0, 0.1, 0.5, 1, 1, 1}}, 100, "knots[2]", "clamped");
  expect_invalid({.degree = 2, .knots = {0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1}}, 100, "knots[5]",
                 "repeated more than degree times");
  expect_invalid({.degree = 1, .knots = {0, 0, 1}}, 100, "knots", "at least");
  expect_invalid({.degree = 1, .knots = {0, 0, 0.5, 1, 1}, .weights = {1, 1}}, 100, "weights",
                 "one weight per control point");
  expect_invalid({.degree = 1, .knots = {0, 0, 0.5, 1, 1}, .weights = {1, -1, 1}}, 100,
                 "weights[1]", "> 0");
  expect_invalid({.degree = 3, .control_points = 10, .knot_spacing_samples = 5}, 100, "",
                 "only one of");
  // 12 control points over 10 samples cannot all own a sample (Schoenberg-Whitney).
  expect_invalid({.degree = 1, .knots = {0, 0, 0.01, 0.02, 0.03, 1, 1}}, 10, "knots",
                 "Schoenberg-Whitney");
}

}  // namespace
}  // namespace quell

namespace quell {
namespace {

TEST(SampledBasis, EqualsPointEvaluationForRationalBases) {
  // The sampled rows (Taylor/Horner per span, quotient rule for NURBS) against the direct
  // Cox-de Boor evaluation at each parameter (The NURBS Book A2.3 and Eq. 4.8).
  for (const SplineSpec& spec : representative_specs()) {
    const int samples = 301;
    const double ts = 1e-3, T = (samples - 1) * ts;
    const Spline s = make_spline(spec, samples);
    const SampledBasis b = sample_basis(s, samples, ts, 3);
    for (int k = 0; k < samples; k += 7) {
      const BasisPoint bp = evaluate_basis(s, static_cast<double>(k) / (samples - 1), 3);
      ASSERT_EQ(bp.first, b.N(0).first_col[k]);
      for (int r = 0; r <= 3; ++r)
        for (int i = 0; i <= s.degree; ++i)
          EXPECT_NEAR(b.N(r).values(k, i), bp.ders(r, i) / std::pow(T, r),
                      1e-9 * (1 + std::abs(bp.ders(r, i) / std::pow(T, r))))
              << "k " << k << " r " << r << " i " << i;
    }
  }
}

TEST(HugePages, AdviceStaysInsideTheBufferOnWholePages) {
  constexpr std::uintptr_t huge = detail::kHugePageBytes;
  // 4.8 MB starting 16 bytes past a huge page: the one whole page after the first boundary.
  const auto r = detail::whole_huge_pages(5 * huge + 16, 4'800'000);
  EXPECT_EQ(r.first, 6 * huge);
  EXPECT_EQ(r.last, 7 * huge);
  // Aligned and exactly two pages: both.
  const auto exact = detail::whole_huge_pages(4 * huge, 2 * huge);
  EXPECT_EQ(exact.first, 4 * huge);
  EXPECT_EQ(exact.last, 6 * huge);
  // Smaller than a page, or straddling one boundary only: nothing.
  EXPECT_EQ(detail::whole_huge_pages(3 * huge + 8, huge).last, 0u);
  EXPECT_EQ(detail::whole_huge_pages(3 * huge - 8, 100).last, 0u);
  // The advice on a real buffer leaves its contents alone.
  std::vector<double> buffer(1 << 20, 1.5);
  detail::advise_huge_pages(buffer.data(), buffer.size() * sizeof(double));
  for (double v : buffer) ASSERT_EQ(v, 1.5);
}

TEST(CommandDerivativePeaks, EqualSampledBasisPeaksForEachSplineKind) {
  // The per-span Taylor form (rational: per-sample evaluation) against max |N_r p| of the
  // sampled basis; degree 2 checks that derivative 3 (above the degree) is zero.
  std::vector<SplineSpec> specs = representative_specs();
  specs.push_back({.degree = 2, .control_points = 30});
  specs.push_back({.degree = 5, .knot_spacing_samples = 200});
  for (const SplineSpec& spec : specs) {
    const int samples = 3001;
    const double ts = 1e-4;
    const Spline s = make_spline(spec, samples);
    const SampledBasis b = sample_basis(s, samples, ts, 3);
    Eigen::VectorXd p = Eigen::VectorXd::LinSpaced(s.control_points(), -1, 2);
    for (int i = 0; i < p.size(); ++i) p(i) += std::sin(1.7 * i);
    const std::vector<double> peaks = command_derivative_peaks(s, p, samples, ts, 3);
    ASSERT_EQ(peaks.size(), 3u);
    for (int r = 1; r <= 3; ++r) {
      const double expected = (b.N(r) * p).cwiseAbs().maxCoeff();
      EXPECT_NEAR(peaks[r - 1], expected, 1e-10 * (1 + expected))
          << "degree " << s.degree << " derivative " << r;
    }
    if (s.degree == 2) {
      EXPECT_EQ(peaks[2], 0.0);
    }
  }
}

}  // namespace
}  // namespace quell
