// The streaming compensator: same commands as the batch limited look-ahead, a fixed delay,
// bounded memory, limits held.
#include <gtest/gtest.h>

#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/streaming.hpp"
#include "reference.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

StreamSettings seed_stream_settings() {
  return {.sample_time_s = 1e-4,
          .degree = 5,
          .knot_spacing_samples = 200,
          .window_samples = 2000,
          .commit_samples = 1000};
}

std::vector<double> stream(StreamingCompensator& c, const Eigen::VectorXd& x, long segment) {
  std::vector<double> command;
  for (long k = 0; k < x.size(); k += segment) {
    const long n = std::min<long>(segment, x.size() - k);
    EXPECT_EQ(c.push(std::span<const double>(x.data() + k, n), command), SolverStatus::kOptimal)
        << c.message();
  }
  EXPECT_EQ(c.finish(command), SolverStatus::kOptimal) << c.message();
  return command;
}

TEST(Streaming, MatchesTheBatchLimitedLookaheadBeforeTheFinalWindow) {
  // Same uniform knots (every 200 samples from t = 0), same windows: the committed
  // coefficients agree until the batch job's clamped end changes the last windows.
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  job.spline = {.degree = 5, .knot_spacing_samples = 200};
  job.lookahead = {LookaheadMode::kLimited, 2000, 1000};
  const CompensationResult batch = compensate(job);
  ASSERT_TRUE(batch.succeeded()) << batch.solver.message;
  for (std::size_t a = 0; a < 2; ++a) {
    StreamingCompensator c(job.axes[a].plant, seed_stream_settings());
    const std::vector<double> command = stream(c, job.axes[a].desired, 100);
    ASSERT_EQ(command.size(), 10001u);
    double worst = 0;
    for (int k = 0; k < 7000; ++k)
      worst = std::max(worst, std::abs(command[k] - batch.axes[a].command(k)));
    EXPECT_LE(worst, 1e-9 * batch.axes[a].command.cwiseAbs().maxCoeff()) << a;
  }
}

TEST(Streaming, SeedButterflyWithinTenPercentOfFullLookahead) {
  // Against the full look-ahead solution on the same spline (uniform, every 200 samples).
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  job.spline = {.degree = 5, .knot_spacing_samples = 200};
  const CompensationResult full = compensate(job);
  for (std::size_t a = 0; a < 2; ++a) {
    StreamingCompensator c(job.axes[a].plant, seed_stream_settings());
    const std::vector<double> command = stream(c, job.axes[a].desired, 100);
    const Eigen::Map<const Eigen::VectorXd> u(command.data(), command.size());
    const LinearSystem g = discretize_zoh(to_state_space(job.axes[a].plant), 1e-4);
    const Eigen::VectorXd y = simulate(g, u.array() - u(0)).array() + u(0);
    const double rms = std::sqrt((job.axes[a].desired - y).squaredNorm() / y.size());
    EXPECT_LE(rms, 1.10 * full.axes[a].metrics.rms_error) << a;
  }
}

TEST(Streaming, FixedDelayAndBoundedMemory) {
  StreamSettings s{.sample_time_s = 1e-3,
                   .degree = 3,
                   .knot_spacing_samples = 20,
                   .window_samples = 400,
                   .commit_samples = 200};
  StreamingCompensator c(testing::single_mode(5, 0.05), s);
  EXPECT_EQ(c.delay_samples(), 400);
  std::vector<double> command;
  std::size_t retained_at_10k = 0;
  for (long k = 0; k < 100000; k += 50) {
    std::vector<double> seg(50);
    for (long i = 0; i < 50; ++i)
      seg[i] = std::sin(2e-3 * (k + i)) * std::min(1.0, (k + i) / 500.0);
    ASSERT_EQ(c.push(seg, command), SolverStatus::kOptimal) << c.message();
    // Sample j is emitted once sample j + delay has arrived: exactly, after the first window.
    EXPECT_EQ(static_cast<long>(command.size()), std::max(0L, k + 50 - 400));
    if (k + 50 == 10000) retained_at_10k = c.retained_values();
  }
  // Ten times the stream, the same memory (within the compaction slack).
  EXPECT_LE(c.retained_values(), retained_at_10k + 2 * 400);
  ASSERT_EQ(c.finish(command), SolverStatus::kOptimal);
  EXPECT_EQ(command.size(), 100000u);
}

TEST(Streaming, LimitsHold) {
  const CompensationJob job = testing::load_seed_job("seed_butterfly_limits_job.json");
  StreamSettings s = seed_stream_settings();
  s.limits.command.velocity() = 60.0;
  s.limits.command.acceleration() = 4500.0;
  StreamingCompensator c(job.axes[0].plant, s);
  const std::vector<double> command = stream(c, job.axes[0].desired, 100);
  double vmax = 0;
  for (std::size_t k = 1; k + 1 < command.size(); ++k)
    vmax = std::max(vmax, std::abs(command[k + 1] - command[k - 1]) / 2e-4);
  EXPECT_LE(vmax, 60.0 * 1.001);  // central differences of a spline held to 60 mm/s
}

/// The command of a stream pushed in 100-sample segments, with work_ahead() run until it has
/// nothing left after every push when `ahead`; `steps` counts the steps that did something.
/// Before each step, has_work_ahead() must say whether the step will do something (the
/// service wakes a thread for the work ahead only then).
std::vector<double> stream_ahead(const PlantModel& plant, const StreamSettings& s,
                                 const Eigen::VectorXd& x, bool ahead, long& steps) {
  StreamingCompensator c(plant, s);
  std::vector<double> command;
  for (long k = 0; k < x.size(); k += 100) {
    const long n = std::min<long>(100, x.size() - k);
    EXPECT_EQ(c.push(std::span<const double>(x.data() + k, n), command), SolverStatus::kOptimal)
        << c.message();
    for (int i = 0; ahead; ++i) {
      const bool predicted = c.has_work_ahead();
      const bool did = c.work_ahead();
      EXPECT_EQ(predicted, did) << "has_work_ahead() before the step after sample " << k + n;
      if (!did) break;
      ++steps;
      if (i > 100) {
        ADD_FAILURE() << "work_ahead() never runs out of work";
        break;
      }
    }
  }
  EXPECT_EQ(c.finish(command), SolverStatus::kOptimal) << c.message();
  return command;
}

TEST(Streaming, WorkingAheadChangesNoCommand) {
  // The same windows solved between pushes (and the first ones built before their samples
  // arrive) give the same numbers: bit for bit, with and without binding limits.
  const CompensationJob job = testing::load_seed_job("seed_butterfly_limits_job.json");
  StreamSettings s = seed_stream_settings();
  s.knot_spacing_samples = 100;
  for (const bool limits : {false, true}) {
    if (limits) {
      s.limits.command.velocity() = 60.0;
      s.limits.command.acceleration() = 4500.0;
    }
    long steps = 0, none = 0;
    const std::vector<double> plain =
        stream_ahead(job.axes[0].plant, s, job.axes[0].desired, false, none);
    const std::vector<double> ahead =
        stream_ahead(job.axes[0].plant, s, job.axes[0].desired, true, steps);
    ASSERT_EQ(plain.size(), 10001u);
    EXPECT_EQ(ahead, plain) << "limits " << limits;
    // Windows start every B - degree x h = 500 samples here (the next window starts where the
    // first uncommitted column does): the 17 at k0 = 0 .. 8000 have all their samples before
    // the end and were solved ahead; the first two layouts were built ahead.
    EXPECT_EQ(steps, 17 + 2) << "limits " << limits;
  }
}

TEST(Streaming, RejectsAWindowShorterThanOneSupport) {
  StreamSettings s = seed_stream_settings();
  s.window_samples = 1000;  // support is 6 x 200 samples
  try {
    StreamingCompensator c(testing::seed_x(), s);
    ADD_FAILURE() << "accepted";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "window_samples");
  }
}

}  // namespace
}  // namespace quell
