// Limited look-ahead (claim 2): agreement with full look-ahead, limits per window,
// cancellation and validation.
#include <random>

#include <gtest/gtest.h>

#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/job.hpp"
#include "quell/lookahead.hpp"
#include "quell/metrics.hpp"
#include "reference.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

CompensationJob limited(CompensationJob job, int window, int commit) {
  job.lookahead = {LookaheadMode::kLimited, window, commit};
  return job;
}

TEST(Lookahead, WindowCoveringEverythingIsTheFullSolution) {
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job_small.json");
  const CompensationResult full = compensate(job);
  const CompensationResult one = compensate(limited(job, 1001, 1001));
  ASSERT_TRUE(one.succeeded()) << one.solver.message;
  for (std::size_t a = 0; a < 2; ++a)
    EXPECT_LE((one.axes[a].control_points - full.axes[a].control_points).cwiseAbs().maxCoeff(),
              1e-8 * full.axes[a].control_points.cwiseAbs().maxCoeff());
}

TEST(Lookahead, SeedButterflyWithinTenPercentOfFullLookahead) {
  // Windows of 0.2 s (W) committing 0.1 s (B) at 10 kHz; the issue asks for within 10 % of
  // the full look-ahead RMS error (the patent's Table 2 reports identical errors).
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  const CompensationResult full = compensate(job);
  const CompensationResult lim = compensate(limited(job, 2000, 1000));
  ASSERT_TRUE(lim.succeeded()) << lim.solver.message;
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_LE(lim.axes[a].metrics.rms_error, 1.10 * full.axes[a].metrics.rms_error);
    EXPECT_GE(lim.axes[a].metrics.rms_error, full.axes[a].metrics.rms_error * (1 - 1e-9));
  }
  ASSERT_TRUE(lim.contour.has_value());
  EXPECT_LE(lim.contour->rms_error, 1.10 * full.contour->rms_error);
}

/// A smooth random path: a sum of random low-frequency sines, started at rest by a ramp-in.
Eigen::VectorXd random_path(int samples, double ts, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> amp(-2, 2), freq(0.1, 3.0), phase(0, 6.28);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(samples);
  for (int c = 0; c < 8; ++c) {
    const double a = amp(rng), f = freq(rng), ph = phase(rng);
    for (int k = 0; k < samples; ++k) x(k) += a * std::sin(2 * 3.14159265358979 * f * k * ts + ph);
  }
  for (int k = 0; k < samples; ++k) {
    const double t = std::min(1.0, k * ts / 0.5);  // quintic ramp-in over 0.5 s
    x(k) = (x(k) - x(0)) * (10 * std::pow(t, 3) - 15 * std::pow(t, 4) + 6 * std::pow(t, 5));
  }
  return x;
}

TEST(Lookahead, LongRandomPathsWithinTenPercentOfFullLookahead) {
  // 20 s at 1 kHz on the seed X axis (its slowest mode, 42.6 Hz at zeta 0.007, has a time
  // constant 1 / (zeta w) = 0.53 s): windows of 1.6 s, about three time constants.
  for (unsigned seed : {1u, 2u, 3u}) {
    CompensationJob job;
    job.sample_time_s = 1e-3;
    job.axes.push_back({"x", random_path(20001, 1e-3, seed), testing::seed_x()});
    job.spline = {.degree = 5, .knot_spacing_samples = 25};
    const CompensationResult full = compensate(job);
    const CompensationResult lim = compensate(limited(job, 1600, 800));
    ASSERT_TRUE(full.succeeded() && lim.succeeded()) << lim.solver.message;
    EXPECT_LE(lim.axes[0].metrics.rms_error, 1.10 * full.axes[0].metrics.rms_error) << seed;
    EXPECT_LT(lim.axes[0].metrics.rms_error, 0.05 * lim.axes[0].metrics.uncompensated_rms_error);
  }
}

TEST(Lookahead, LimitsHoldInEveryWindow) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_limits_job.json");
  job.limits.command.velocity() = 60.0;
  job.limits.command.acceleration() = 4500.0;
  job.limits.output.velocity() = 101.0;  // the desired itself peaks at 100 mm/s
  const CompensationResult lim = compensate(limited(job, 2000, 1000));
  ASSERT_TRUE(lim.succeeded()) << lim.solver.message;
  for (const AxisResult& a : lim.axes) {
    EXPECT_LE(a.metrics.command_peak.velocity, 60.0 * (1 + 1e-9)) << a.name;
    EXPECT_LE(a.metrics.command_peak.acceleration, 4500.0 * (1 + 1e-9)) << a.name;
    EXPECT_LE(gradient(a.predicted_output, job.sample_time_s).cwiseAbs().maxCoeff(), 101.0 * 1.01);
    EXPECT_LT(a.metrics.rms_error, 0.2 * a.metrics.uncompensated_rms_error) << a.name;
  }
}

TEST(Lookahead, WarmStartedWindowsGiveTheColdStartCoefficients) {
  // Each window's QP has one optimum; starting it from the previous window's active limits
  // must not change the committed coefficients, only the iterations.
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  const AxisJob& axis = job.axes[1];
  const Spline spline = make_spline({.degree = 5, .knot_spacing_samples = 100},
                                    static_cast<int>(axis.desired.size()));
  const SampledBasis basis =
      sample_basis(spline, static_cast<int>(axis.desired.size()), job.sample_time_s, 3);
  const SampledColumns columns(basis, spline);
  const LinearSystem g = discretize_zoh(to_state_space(axis.plant), job.sample_time_s);
  const Eigen::VectorXd target = axis.desired.array() - axis.desired(0);
  const Eigen::VectorXd initial = Eigen::Vector3d::Zero();  // the path starts at rest
  const WindowedResult free =
      solve_windowed(g, columns, spline.control_points(), {{0, 1.0, std::nullopt}}, {target},
                     initial, {}, {2000, 1000}, 1e-4);
  ASSERT_EQ(free.status, SolverStatus::kOptimal) << free.message;
  DerivativeLimits limits;  // below the unconstrained command's peaks
  const double v_limit = 0.8 * (basis.N(1) * free.p).cwiseAbs().maxCoeff();
  const double a_limit = 0.7 * (basis.N(2) * free.p).cwiseAbs().maxCoeff();
  limits.velocity() = v_limit;
  limits.acceleration() = a_limit;
  WindowedResult run[2];
  for (int warm = 0; warm < 2; ++warm) {
    run[warm] = solve_windowed(g, columns, spline.control_points(), {{0, 1.0, std::nullopt}},
                               {target}, initial, limits, {2000, 1000, warm == 1}, 1e-4);
    ASSERT_EQ(run[warm].status, SolverStatus::kOptimal) << run[warm].message;
  }
  EXPECT_EQ(run[0].stats.warm_started_windows, 0);
  EXPECT_GT(run[1].stats.warm_started_windows, 0);
  EXPECT_LT(run[1].stats.qp_iterations, run[0].stats.qp_iterations);
  // Equal up to the QP's feasibility tolerance (1e-9 relative): a row violated by less than
  // that may be enforced in one run and not in the other, and later windows carry the
  // difference on through the committed coefficients (seen: 5e-9 relative).
  EXPECT_LE((run[1].p - run[0].p).cwiseAbs().maxCoeff(), 1e-7 * run[0].p.cwiseAbs().maxCoeff());
  const Eigen::VectorXd v = basis.N(1) * run[1].p, a = basis.N(2) * run[1].p;
  EXPECT_LE(v.cwiseAbs().maxCoeff(), v_limit * (1 + 1e-9));
  EXPECT_LE(a.cwiseAbs().maxCoeff(), a_limit * (1 + 1e-9));
  EXPECT_GE(v.cwiseAbs().maxCoeff(), v_limit * (1 - 1e-6));  // the limits bind
}

TEST(Lookahead, ProgressIsReportedAndCancelStopsTheJob) {
  const CompensationJob job =
      limited(testing::load_seed_job("seed_butterfly_job.json"), 2000, 1000);
  std::vector<double> seen;
  const CompensationResult done = compensate(job, [&](double f) {
    seen.push_back(f);
    return true;
  });
  ASSERT_TRUE(done.succeeded());
  ASSERT_GE(seen.size(), 10u);  // one report per window and axis
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_DOUBLE_EQ(seen.back(), 1.0);
  const CompensationResult cancelled = compensate(job, [](double f) { return f < 0.3; });
  EXPECT_EQ(cancelled.solver.status, SolverStatus::kCancelled);
  EXPECT_TRUE(cancelled.axes.empty());
}

TEST(Lookahead, RejectsWindowsTooSmallForOneBasisFunction) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job_small.json");
  try {
    validate(limited(job, 50, 25));  // one support is 6 spans of ~21 samples
    ADD_FAILURE() << "accepted";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "lookahead.window_samples");
  }
  try {
    validate(limited(job, 500, 600));
    ADD_FAILURE() << "accepted";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "lookahead.commit_samples");
  }
}

}  // namespace
}  // namespace quell

namespace quell {
namespace {

TEST(Lookahead, ADivergingWindowRecursionIsNotReportedAsOptimal) {
  // Knots every 5 samples at 10 kHz: every window looks solvable, but the recursion of
  // committed coefficients blows up (found by the dashboard's tests). It must fail loudly.
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  job.spline = {.degree = 5, .knot_spacing_samples = 5};
  job.lookahead = {LookaheadMode::kLimited, 2000, 1000};
  const CompensationResult res = compensate(job);
  if (res.succeeded()) {
    for (const AxisResult& a : res.axes) {
      EXPECT_TRUE(a.command.allFinite());
      EXPECT_LT(a.metrics.rms_error, a.metrics.uncompensated_rms_error) << a.name;
    }
  } else {
    EXPECT_EQ(res.solver.status, SolverStatus::kIllConditioned) << res.solver.message;
    EXPECT_TRUE(res.axes.empty());
  }
}

}  // namespace
}  // namespace quell
