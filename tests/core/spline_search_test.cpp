// Chosen B-spline parameters (claim 8): the search against a brute-force scan of compensate()
// over every count, which is exactly what the search promises (the smallest count of
// [min_control_points, max_control_points] whose worst-axis RMS error meets target_rms).
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "quell/bspline.hpp"
#include "quell/error.hpp"
#include "quell/job.hpp"
#include "quell/spline_search.hpp"
#include "reference.hpp"

namespace quell {
namespace {

using Mode = SplineSearchSpec::Mode;

double worst_rms(const CompensationResult& r) {
  double worst = 0;
  for (const AxisResult& a : r.axes) worst = std::max(worst, a.metrics.rms_error);
  return worst;
}

/// Worst-axis RMS error of compensate() at each count of [lo, hi]: the brute force.
std::vector<double> brute_force(CompensationJob job, int lo, int hi) {
  job.spline.search.reset();
  std::vector<double> rms;
  for (int n = lo; n <= hi; ++n) {
    job.spline.control_points = n;
    const CompensationResult r = compensate(job);
    EXPECT_TRUE(r.succeeded()) << n << ": " << r.solver.message;
    rms.push_back(worst_rms(r));
  }
  return rms;
}

CompensationJob auto_job(CompensationJob job, std::optional<double> target, int lo, int hi) {
  job.spline.control_points.reset();
  job.spline.search = SplineSearchSpec{.mode = Mode::kControlPoints,
                                       .target_rms = target,
                                       .min_control_points = lo,
                                       .max_control_points = hi};
  return job;
}

CompensationJob seed() {
  return testing::load_seed_job("seed_butterfly_job.json");
}

void expect_rel(double got, double expected, double rel, const std::string& what) {
  EXPECT_NEAR(got, expected, rel * std::abs(expected)) << what;
}

TEST(SplineSearch, AutoCountIsTheSmallestThatMeetsTheTargetByBruteForce) {
  constexpr int lo = 6, hi = 60;   // 53..59 miss the target that 51 meets
  constexpr double target = 7e-4;  // m: the seed job's error at its own 51 points is ~6e-4
  const CompensationResult res = compensate(auto_job(seed(), target, lo, hi));
  ASSERT_TRUE(res.succeeded()) << res.solver.message;
  ASSERT_TRUE(res.spline_search.has_value());
  const SplineSearchReport& rep = *res.spline_search;
  const std::vector<double> brute = brute_force(seed(), lo, hi);
  const auto first = std::find_if(brute.begin(), brute.end(), [](double r) { return r <= target; });
  ASSERT_NE(first, brute.end()) << "no count of the range meets the target";
  const int expected = lo + static_cast<int>(first - brute.begin());
  EXPECT_EQ(rep.chosen_control_points, expected);
  EXPECT_TRUE(rep.target_met);
  EXPECT_EQ(rep.mode, "control_points");
  // The error is not monotone in the count: some larger count misses the target again, so a
  // bisection or doubling over the range could return a count that is not the smallest.
  EXPECT_TRUE(std::any_of(first + 1, brute.end(), [](double r) { return r > target; }));
  // Every count from lo to the chosen one was solved, each with the whole job's error.
  ASSERT_EQ(rep.trajectory.size(), static_cast<std::size_t>(expected - lo + 1));
  for (std::size_t i = 0; i < rep.trajectory.size(); ++i) {
    EXPECT_EQ(rep.trajectory[i].control_points, lo + static_cast<int>(i));
    ASSERT_TRUE(rep.trajectory[i].rms_error.has_value());
    expect_rel(*rep.trajectory[i].rms_error, brute[i], 1e-12, "count " + std::to_string(lo + i));
  }
  // The result is the job at the chosen count, contour included.
  expect_rel(worst_rms(res), brute[expected - lo], 1e-12, "chosen");
  EXPECT_TRUE(res.contour.has_value());
  EXPECT_EQ(rep.knots, uniform_clamped_knots(5, expected));
}

TEST(SplineSearch, WithoutTargetTheBestCountOfTheBudget) {
  constexpr int lo = 40, hi = 60;
  const CompensationResult res = compensate(auto_job(seed(), std::nullopt, lo, hi));
  ASSERT_TRUE(res.succeeded()) << res.solver.message;
  const SplineSearchReport& rep = *res.spline_search;
  const std::vector<double> brute = brute_force(seed(), lo, hi);
  const int best =
      lo + static_cast<int>(std::min_element(brute.begin(), brute.end()) - brute.begin());
  EXPECT_EQ(rep.chosen_control_points, best);
  EXPECT_EQ(rep.trajectory.size(), static_cast<std::size_t>(hi - lo + 1));
  EXPECT_FALSE(rep.target_met);
  EXPECT_TRUE(res.solver.message.empty()) << res.solver.message;
}

TEST(SplineSearch, UnreachableTargetReportsTheBestAndSaysSo) {
  constexpr int lo = 40, hi = 50;
  const CompensationResult res = compensate(auto_job(seed(), 1e-9, lo, hi));
  ASSERT_TRUE(res.succeeded()) << res.solver.message;
  const std::vector<double> brute = brute_force(seed(), lo, hi);
  EXPECT_EQ(res.spline_search->chosen_control_points,
            lo + static_cast<int>(std::min_element(brute.begin(), brute.end()) - brute.begin()));
  EXPECT_FALSE(res.spline_search->target_met);
  EXPECT_NE(res.solver.message.find("no candidate reaches target_rms"), std::string::npos)
      << res.solver.message;
}

TEST(SplineSearch, LimitsAndSettleCountInEveryCandidate) {
  // Binding v/a limits, initial conditions and a 50 ms settle hold: each candidate's error is
  // the whole job's (brute force through compensate at each count).
  CompensationJob job = testing::load_seed_job("seed_butterfly_limits_job.json");
  job.settle_s = 0.05;
  constexpr int lo = 44, hi = 56;
  const std::vector<double> brute = brute_force(job, lo, hi);
  // A target the range meets somewhere after its start: the median of the scan.
  std::vector<double> sorted = brute;
  std::sort(sorted.begin(), sorted.end());
  const double target = sorted[sorted.size() / 2];
  const CompensationResult res = compensate(auto_job(job, target, lo, hi));
  ASSERT_TRUE(res.succeeded()) << res.solver.message;
  const auto first =
      std::find_if(brute.begin(), brute.end(), [&](double r) { return r <= target; });
  const int expected = lo + static_cast<int>(first - brute.begin());
  EXPECT_EQ(res.spline_search->chosen_control_points, expected);
  expect_rel(worst_rms(res), brute[expected - lo], 1e-9, "chosen");
  // The reported knot vector spans move + hold: given as explicit knots it is the same job.
  CompensationJob again = job;
  again.spline.control_points.reset();
  again.spline.knots = res.spline_search->knots;
  EXPECT_GT(res.spline_search->knots.size(), static_cast<std::size_t>(expected + 6));
  const CompensationResult same = compensate(again);
  ASSERT_TRUE(same.succeeded()) << same.solver.message;
  expect_rel(worst_rms(same), worst_rms(res), 1e-9, "explicit knots");
}

TEST(SplineSearch, ProgressStaysInRangeAndCancelStops) {
  std::vector<double> seen;
  const CompensationResult res = compensate(auto_job(seed(), 7e-4, 45, 60), [&](double f) {
    seen.push_back(f);
    return true;
  });
  ASSERT_TRUE(res.succeeded());
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_LE(seen.back(), 1.0);
  int calls = 0;
  const CompensationResult cancelled =
      compensate(auto_job(seed(), 7e-4, 45, 60), [&](double) { return ++calls < 5; });
  EXPECT_EQ(cancelled.solver.status, SolverStatus::kCancelled);
  EXPECT_TRUE(cancelled.axes.empty());
}

TEST(SplineSearch, CandidatesThatCannotMeetTheLimitsAreReportedNotChosen) {
  // A velocity limit below the desired's initial velocity: every count is infeasible, so the
  // job fails with the last candidate's reason and the trajectory says so for each count.
  CompensationJob job = testing::load_seed_job("seed_butterfly_limits_job.json");
  job.limits.command.velocity() = 1e-9;
  const CompensationResult res = compensate(auto_job(job, 1e-3, 40, 43));
  EXPECT_EQ(res.solver.status, SolverStatus::kInfeasible);
  EXPECT_NE(res.solver.message.find("spline search: no candidate solved"), std::string::npos)
      << res.solver.message;
  ASSERT_TRUE(res.spline_search.has_value());
  ASSERT_EQ(res.spline_search->trajectory.size(), 4u);
  for (const SplineSearchStep& step : res.spline_search->trajectory) {
    EXPECT_EQ(step.status, "infeasible");
    EXPECT_FALSE(step.rms_error.has_value());
  }
  EXPECT_FALSE(res.spline_search->target_met);
}

void expect_refused(const CompensationJob& job, const std::string& field) {
  try {
    validate(job);
    ADD_FAILURE() << "accepted; expected a refusal of " << field;
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

TEST(SplineSearch, ValidationNamesTheField) {
  expect_refused(auto_job(seed(), 0.0, 6, 60), "spline.target_rms");
  expect_refused(auto_job(seed(), 1e-3, 3, 60), "spline.min_control_points");
  expect_refused(auto_job(seed(), 1e-3, 60, 50), "spline.max_control_points");
  // Too many candidates for the budget, and a count the samples cannot support.
  expect_refused(auto_job(seed(), 1e-3, 6, 6 + kMaxSplineSearchCandidates),
                 "spline.max_control_points");
  CompensationJob short_job = seed();
  short_job.axes.resize(1);
  short_job.axes[0].desired.conservativeResize(60);
  expect_refused(auto_job(short_job, 1e-3, 40, 100), "spline.max_control_points");
  CompensationJob limited = auto_job(seed(), 1e-3, 6, 60);
  limited.lookahead = {LookaheadMode::kLimited, 2000, 500};
  expect_refused(limited, "lookahead.mode");
  CompensationJob weighted = auto_job(seed(), 1e-3, 6, 60);
  weighted.spline.weights.assign(51, 1.0);
  expect_refused(weighted, "spline.weights");
  CompensationJob adaptive = seed();
  adaptive.spline.search = SplineSearchSpec{.mode = Mode::kAdaptiveKnots, .min_control_points = 8};
  expect_refused(adaptive, "spline.min_control_points");
  adaptive.spline.search = SplineSearchSpec{.mode = Mode::kAdaptiveKnots, .max_control_points = 40};
  expect_refused(adaptive, "spline.max_control_points");  // below the start's 51
  EXPECT_NO_THROW(validate(auto_job(seed(), 1e-3, 6, 60)));
}

TEST(SplineSearch, MemoryEstimateIsTheWidestCandidate) {
  CompensationJob widest = seed();
  widest.spline.control_points = 90;
  const MemoryEstimate search = estimate_memory(auto_job(seed(), 1e-3, 6, 90));
  EXPECT_DOUBLE_EQ(search.bytes, estimate_memory(widest).bytes);
  EXPECT_GT(search.bytes, estimate_memory(seed()).bytes);
}

TEST(SplineSearch, AdaptiveKnotsRefineWhereTheErrorIs) {
  CompensationJob job = seed();
  job.spline.control_points = 30;
  constexpr double target = 1e-3;
  job.spline.search = SplineSearchSpec{
      .mode = Mode::kAdaptiveKnots, .target_rms = target, .max_control_points = 60};
  const CompensationResult res = compensate(job);
  ASSERT_TRUE(res.succeeded()) << res.solver.message;
  const SplineSearchReport& rep = *res.spline_search;
  EXPECT_EQ(rep.mode, "adaptive_knots");
  ASSERT_GE(rep.trajectory.size(), 2u);
  // Step 0 is the uniform start.
  CompensationJob start = seed();
  start.spline.control_points = 30;
  const CompensationResult uniform = compensate(start);
  expect_rel(*rep.trajectory[0].rms_error, worst_rms(uniform), 1e-12, "start");
  EXPECT_TRUE(rep.trajectory[0].inserted_knots.empty());
  // Step 1 inserts the midpoints of the spans with the most squared error (both axes), at
  // most spans / 8 of them: recomputed here from the uniform result.
  const std::vector<double> g = uniform_clamped_knots(5, 30);
  std::vector<double> breaks(g);
  breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
  const int spans = static_cast<int>(breaks.size()) - 1;
  std::vector<double> energy(spans, 0.0);
  const Eigen::Index samples = uniform.axes[0].desired.size();
  for (Eigen::Index k = 0; k < samples; ++k) {
    const double xi = static_cast<double>(k) / static_cast<double>(samples - 1);
    const int j = std::min(
        spans - 1,
        static_cast<int>(std::upper_bound(breaks.begin(), breaks.end(), xi) - breaks.begin()) - 1);
    for (const AxisResult& a : uniform.axes)
      energy[j] += std::pow(a.desired(k) - a.predicted_output(k), 2);
  }
  std::vector<int> order(spans);
  for (int j = 0; j < spans; ++j) order[j] = j;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return energy[a] > energy[b]; });
  std::set<double> expected;
  for (int i = 0; i < std::max(1, spans / 8); ++i)
    expected.insert(0.5 * (breaks[order[i]] + breaks[order[i] + 1]));
  const std::vector<double>& inserted = rep.trajectory[1].inserted_knots;
  ASSERT_EQ(inserted.size(), expected.size());
  for (double u : inserted) EXPECT_EQ(expected.count(u), 1u) << u;
  // Stopped at the target or the budget; the chosen vector is the start plus every insertion,
  // a valid clamped knot vector, and as explicit knots it gives the same error.
  std::vector<double> all = g;
  for (const SplineSearchStep& step : rep.trajectory)
    all.insert(all.end(), step.inserted_knots.begin(), step.inserted_knots.end());
  std::sort(all.begin(), all.end());
  if (rep.target_met) {
    EXPECT_LE(worst_rms(res), target);
    EXPECT_EQ(rep.knots, all);
  }
  EXPECT_LE(rep.chosen_control_points, 60);
  EXPECT_EQ(rep.chosen_control_points, static_cast<int>(rep.knots.size()) - 6);
  CompensationJob again = seed();
  again.spline.control_points.reset();
  again.spline.knots = rep.knots;
  const CompensationResult same = compensate(again);
  ASSERT_TRUE(same.succeeded()) << same.solver.message;
  expect_rel(worst_rms(same), worst_rms(res), 1e-12, "explicit knots");
  for (const SplineSearchStep& step : rep.trajectory)
    std::printf("adaptive: %d control points, worst-axis RMS %.4g\n", step.control_points,
                step.rms_error.value_or(-1));
}

}  // namespace
}  // namespace quell
