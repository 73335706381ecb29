// Travel limits (limits.command.position / limits.output.position, claim 4) in the 2-norm
// solve: checked by their own laws (the bound holds and binds, an offset of the whole job moves
// the solution rigidly) and by refusal messages naming the sample or field.
#include <gtest/gtest.h>

#include "quell/error.hpp"
#include "quell/job.hpp"
#include "reference.hpp"

namespace quell {
namespace {

CompensationJob x_axis_job(double offset) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  job.axes.resize(1);
  job.axes[0].desired.array() += offset;
  return job;
}

TEST(TravelLimits, OvershootingCommandComesBackInside) {
  constexpr double kOffset = 5.0;  // u0 = 5: the bound on the deviation is max - 5
  CompensationJob job = x_axis_job(kOffset);
  const CompensationResult free = compensate(job);
  ASSERT_TRUE(free.succeeded());
  const Eigen::VectorXd& u = free.axes[0].command;
  // A travel that the unconstrained command leaves by 2 % of its span (at its top).
  const double bound = u.maxCoeff() - 0.02 * (u.maxCoeff() - u.minCoeff());
  ASSERT_LT(bound, u.maxCoeff());
  const TravelRange range{std::nullopt, bound};
  job.limits.command.position = {range};
  const CompensationResult r = compensate(job);
  ASSERT_TRUE(r.succeeded()) << r.solver.message;
  const Eigen::VectorXd& c = r.axes[0].command;
  const double scale = 1e-9 * std::abs(bound);
  // Within the travel at every sample, and on it somewhere (the limit binds).
  EXPECT_LE(c.maxCoeff(), bound + scale);
  EXPECT_GT(c.maxCoeff(), bound - 1e3 * scale);
  EXPECT_GE(r.axes[0].metrics.rms_error, free.axes[0].metrics.rms_error);

  // The same job without the offset, and its travel without it: the same command less 5.
  CompensationJob plain = x_axis_job(0);
  plain.limits.command.position = {{std::nullopt, bound - kOffset}};
  const CompensationResult rp = compensate(plain);
  ASSERT_TRUE(rp.succeeded()) << rp.solver.message;
  EXPECT_LT((rp.axes[0].control_points.array() + kOffset - r.axes[0].control_points.array())
                .abs()
                .maxCoeff(),
            1e-8);
}

TEST(TravelLimits, OutputTravelHoldsAtEverySample) {
  CompensationJob job = x_axis_job(-2.0);
  const CompensationResult free = compensate(job);
  ASSERT_TRUE(free.succeeded());
  const Eigen::VectorXd& y = free.axes[0].predicted_output;
  const double bottom = y.minCoeff() + 0.3 * (free.axes[0].desired.minCoeff() - y.minCoeff());
  ASSERT_GT(bottom, y.minCoeff());
  job.limits.output.position = {{bottom, std::nullopt}};
  const CompensationResult r = compensate(job);
  ASSERT_TRUE(r.succeeded()) << r.solver.message;
  EXPECT_GE(r.axes[0].predicted_output.minCoeff(), bottom - 1e-9 * std::abs(bottom));
  EXPECT_LT(r.axes[0].predicted_output.minCoeff(), bottom + 1e-6);  // binds
}

TEST(TravelLimits, TravelBelowTheStartIsInfeasibleAndNamed) {
  CompensationJob job = x_axis_job(1.0);  // starts at 1
  job.limits.command.position = {{std::nullopt, 0.5}};
  const CompensationResult r = compensate(job);
  EXPECT_EQ(r.solver.status, SolverStatus::kInfeasible);
  EXPECT_NE(r.solver.message.find("limits.command.position.max (0.5)"), std::string::npos)
      << r.solver.message;
  EXPECT_NE(r.solver.message.find("(sample "), std::string::npos) << r.solver.message;
}

TEST(TravelLimits, ValidationNamesTheField) {
  const auto field = [](const CompensationJob& j) {
    try {
      validate(j);
    } catch (const InvalidInput& e) {
      return e.field() + ": " + e.problem();
    }
    return std::string("(accepted)");
  };
  CompensationJob job = testing::load_seed_job("seed_butterfly_job_small.json");
  CompensationJob reversed = job;
  reversed.limits.command.position = {{1.0, 2.0}, {3.0, 2.0}};
  EXPECT_EQ(field(reversed).rfind("limits.command.position[1]: min", 0), 0) << field(reversed);
  CompensationJob three = job;
  three.limits.output.position = {{0.0, 1.0}, {0.0, 1.0}, {0.0, 1.0}};
  EXPECT_EQ(field(three).rfind("limits.output.position: gives 3", 0), 0) << field(three);
  CompensationJob limited = job;
  limited.limits.command.position = {{-10.0, 10.0}};
  limited.lookahead = {LookaheadMode::kLimited, 400, 100};
  EXPECT_EQ(field(limited).rfind("limits.command.position: travel limits need full", 0), 0)
      << field(limited);
  CompensationJob nan = job;
  nan.limits.command.position = {{std::nullopt, std::nan("")}};
  EXPECT_EQ(field(nan).rfind("limits.command.position.max:", 0), 0) << field(nan);
}

}  // namespace
}  // namespace quell
