// The max-error objective (objective.norm "inf", claim 9) against an independent LP: the
// expected values are scipy.optimize.linprog solutions written by
// tests/reference/norm_reference.py into tests/reference/norm_reference.json.
#include <gtest/gtest.h>

#include "quell/error.hpp"
#include "quell/job.hpp"
#include "reference.hpp"

namespace quell {
namespace {

const nlohmann::json& norm_reference() {
  static const nlohmann::json ref =
      testing::read_json(std::string(QUELL_REFERENCE_DIR) + "/norm_reference.json");
  return ref;
}

CompensationJob seed_job(double offset) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  for (AxisJob& axis : job.axes) axis.desired.array() += offset;
  return job;
}

TEST(MaxErrorObjective, SeedJobMatchesLinprogAndBeatsTheTwoNorm) {
  const nlohmann::json& ref = norm_reference().at("seed_butterfly");
  CompensationJob job = seed_job(ref.at("desired_offset"));
  const CompensationResult l2 = compensate(job);
  ASSERT_TRUE(l2.succeeded()) << l2.solver.message;
  job.objective.norm = ErrorNorm::kInf;
  const CompensationResult inf = compensate(job);
  ASSERT_TRUE(inf.succeeded()) << inf.solver.message;
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const nlohmann::json& r = ref.at("axes").at(a);
    const double lp = r.at("max_error");
    const AxisMetrics& m = inf.axes[a].metrics;
    EXPECT_NEAR(m.max_error, lp, 1e-6 * lp) << job.axes[a].name;
    EXPECT_LT(m.max_error, l2.axes[a].metrics.max_error) << job.axes[a].name;
    // The 2-norm solution's own max error agrees with the script's KKT solve.
    EXPECT_NEAR(l2.axes[a].metrics.max_error, r.at("l2_max_error").get<double>(), 1e-6 * lp);
    // The 2-norm is the better RMS: the LP gives up RMS for the peak.
    EXPECT_GT(m.rms_error, l2.axes[a].metrics.rms_error);
  }
}

TEST(MaxErrorObjective, TravelAndVelocityLimitsWithAnOffsetMatchLinprog) {
  const nlohmann::json& ref = norm_reference().at("seed_butterfly_travel");
  const double offset = ref.at("desired_offset");
  ASSERT_NE(offset, 0.0);  // the absolute travel must be shifted by u0 = x_d(0) = offset
  for (std::size_t a = 0; a < 2; ++a) {
    CompensationJob job = seed_job(offset);
    const nlohmann::json& r = ref.at("axes").at(a);
    const double v = r.at("limits").at("command_velocity");
    const double top = r.at("limits").at("command_position_max");
    job.limits.command.velocity() = v;
    // One range per axis: the other axis gets a travel that does not bind.
    job.limits.command.position = {{std::nullopt, top}, {std::nullopt, top}};
    job.limits.command.position[1 - a].max = 1e3;
    job.objective.norm = ErrorNorm::kInf;
    const CompensationResult inf = compensate(job);
    ASSERT_TRUE(inf.succeeded()) << inf.solver.message;
    const AxisResult& axis = inf.axes[a];
    const double lp = r.at("max_error");
    EXPECT_NEAR(axis.metrics.max_error, lp, 1e-6 * lp) << axis.name;
    EXPECT_LE(axis.command.maxCoeff(), top + 1e-9 * top) << axis.name;
    EXPECT_GT(axis.command.maxCoeff(), top - 1e-6 * top) << axis.name << ": travel binds";
    EXPECT_LE(axis.metrics.command_peak.velocity, v * (1 + 1e-9)) << axis.name;
  }
}

TEST(MaxErrorObjective, WeightedMixLiesBetweenTheNorms) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job_small.json");
  const CompensationResult l2 = compensate(job);
  job.objective.norm = ErrorNorm::kInf;
  const CompensationResult inf = compensate(job);
  job.objective.norm = ErrorNorm::kTwo;
  job.objective.max_error_weight = 1.0;
  const CompensationResult mix = compensate(job);
  ASSERT_TRUE(l2.succeeded() && inf.succeeded() && mix.succeeded()) << mix.solver.message;
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const AxisMetrics &m2 = l2.axes[a].metrics, &mi = inf.axes[a].metrics,
                      &mm = mix.axes[a].metrics;
    // Each solution is optimal for its own objective, so the others cannot beat it there.
    EXPECT_LE(mi.max_error, mm.max_error * (1 + 1e-9));
    EXPECT_LE(mm.max_error, m2.max_error * (1 + 1e-9));
    EXPECT_LE(m2.rms_error, mm.rms_error * (1 + 1e-9));
    const auto objective = [](const AxisMetrics& m) {
      return m.rms_error * m.rms_error + m.max_error * m.max_error;
    };
    EXPECT_LE(objective(mm), objective(m2) * (1 + 1e-9));
    EXPECT_LE(objective(mm), objective(mi) * (1 + 1e-9));
    EXPECT_LT(mm.max_error, m2.max_error);  // the weight moves it
  }
}

TEST(MaxErrorObjective, RefusesWhatItCannotSolve) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job_small.json");
  job.objective.norm = ErrorNorm::kInf;
  const auto field = [&](const CompensationJob& j) {
    try {
      validate(j);
    } catch (const InvalidInput& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  CompensationJob limited = job;
  limited.lookahead = {LookaheadMode::kLimited, 400, 100};
  EXPECT_EQ(field(limited), "objective.norm");
  CompensationJob weighted = job;
  weighted.tracking_weights[0] = 0.01;
  EXPECT_EQ(field(weighted), "tracking_weights");
  CompensationJob both = job;
  both.objective.max_error_weight = 1;
  EXPECT_EQ(field(both), "objective.max_error_weight");
  CompensationJob negative = testing::load_seed_job("seed_butterfly_job_small.json");
  negative.objective.max_error_weight = -1;
  EXPECT_EQ(field(negative), "objective.max_error_weight");
}

TEST(MaxErrorObjective, MemoryEstimateCoversTheDenseRows) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  const double l2 = estimate_memory(job).bytes;
  job.objective.norm = ErrorNorm::kInf;
  // N~ alone is (E + 1) x n doubles: 10001 x 51 x 8 B = 4.1 MB.
  EXPECT_GE(estimate_memory(job).bytes - l2, 3 * 10001 * 51 * 8.0);
}

}  // namespace
}  // namespace quell
