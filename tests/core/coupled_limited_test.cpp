// Claims 2 and 11: limited look-ahead for a coupled group (core/src/coupled_windowed.cpp)
// against the full joint solve and the dense windowed scheme of
// tests/reference/coupled_reference.py (coupled_limited_reference.json).
#include <gtest/gtest.h>

#include "coupled_job.hpp"
#include "job_spline.hpp"
#include "quell/bspline.hpp"
#include "quell/job.hpp"
#include "quell/mimo.hpp"
#include "reference.hpp"

namespace quell {
namespace {

using testing::hframe_job;
using testing::read_json;
using testing::to_vector;

double rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

CompensationJob limited(int window, int commit) {
  CompensationJob job = hframe_job();
  job.lookahead = {LookaheadMode::kLimited, window, commit};
  return job;
}

TEST(CoupledLimited, OneWindowOverTheWholeMoveIsTheFullJointSolve) {
  const CompensationResult full = compensate(hframe_job());
  const CompensationResult one = compensate(limited(1001, 1001));
  ASSERT_TRUE(full.succeeded()) << full.solver.message;
  ASSERT_TRUE(one.succeeded()) << one.solver.message;
  EXPECT_EQ(one.coupled.at(0).windows, 1);
  EXPECT_EQ(one.coupled[0].lookahead.mode, LookaheadMode::kLimited);
  EXPECT_EQ(full.coupled.at(0).windows, 0);
  for (std::size_t a = 0; a < 2; ++a) {
    SCOPED_TRACE(full.axes[a].name);
    EXPECT_LT(rel_diff(one.axes[a].control_points, full.axes[a].control_points), 1e-9);
    EXPECT_LT(rel_diff(one.axes[a].predicted_output, full.axes[a].predicted_output), 1e-9);
    EXPECT_NEAR(one.coupled[0].per_axis_fbs[a].rms_error, full.coupled[0].per_axis_fbs[a].rms_error,
                1e-9 * full.coupled[0].per_axis_fbs[a].rms_error);
  }
}

TEST(CoupledLimited, EqualsTheDenseWindowedReferenceAndBeatsPerAxisLimitedFbs) {
  const nlohmann::json ref =
      read_json(std::string(QUELL_REFERENCE_DIR) + "/coupled_limited_reference.json");
  ASSERT_GE(ref.at("cases").size(), 2u);
  for (const auto& c : ref.at("cases")) {
    const int W = c.at("window_samples"), S = c.at("commit_samples");
    SCOPED_TRACE("W " + std::to_string(W) + ", S " + std::to_string(S));
    const CompensationResult r = compensate(limited(W, S));
    ASSERT_TRUE(r.succeeded()) << r.solver.message;
    EXPECT_EQ(r.coupled.at(0).windows, c.at("windows").get<long>());
    for (std::size_t a = 0; a < 2; ++a) {
      const auto& want = c.at("axes")[a];
      SCOPED_TRACE(r.axes[a].name);
      EXPECT_LT(rel_diff(r.axes[a].control_points, to_vector(want.at("control_points"))), 1e-6);
      EXPECT_LT(rel_diff(r.axes[a].predicted_output, to_vector(want.at("predicted_output"))), 1e-6);
      const double rms = want.at("rms_error"), per_axis = want.at("per_axis_fbs_rms_error");
      EXPECT_NEAR(r.axes[a].metrics.rms_error, rms, 1e-6 * rms);
      EXPECT_NEAR(r.coupled[0].per_axis_fbs[a].rms_error, per_axis, 1e-6 * per_axis);
    }
    // The claim, in limited look-ahead as in full: per-axis windows cannot see the racking
    // response to X's command (reference: y 0.0138 -> 0.00011 RMS).
    EXPECT_LT(r.axes[1].metrics.rms_error, r.coupled[0].per_axis_fbs[1].rms_error / 50);
    EXPECT_LT(r.axes[0].metrics.rms_error, r.coupled[0].per_axis_fbs[0].rms_error);
  }
}

/// Order r of every axis' command at every sample of the job's basis (samples x axes).
Eigen::MatrixXd command_derivative(const CompensationJob& job, const CompensationResult& r,
                                   int order) {
  const Spline spline = detail::job_spline(job);
  const SampledBasis basis =
      sample_basis(spline, static_cast<int>(r.axes[0].command.size()), job.sample_time_s, order);
  Eigen::MatrixXd U(r.axes[0].command.size(), r.axes.size());
  for (std::size_t a = 0; a < r.axes.size(); ++a)
    U.col(static_cast<Eigen::Index>(a)) = basis.N(order) * r.axes[a].control_points;
  return U;
}

TEST(CoupledLimited, CommandAndCoupledOutputLimitsHoldAtEverySample) {
  CompensationJob job = limited(150, 50);
  const CompensationResult free = compensate(job);
  ASSERT_TRUE(free.succeeded()) << free.solver.message;
  const double v = 0.8 * free.axes[0].metrics.command_peak.velocity;  // binds on X
  job.limits.command.velocity() = v;
  job.limits.output.acceleration() = 3000;  // binds: the free solve's outputs exceed it
  const CompensationResult r = compensate(job);
  ASSERT_TRUE(r.succeeded()) << r.solver.message;
  const Eigen::MatrixXd velocity = command_derivative(job, r, 1);
  EXPECT_LE(velocity.cwiseAbs().maxCoeff(), v * (1 + 1e-6));
  EXPECT_GT(velocity.col(0).cwiseAbs().maxCoeff(), v * (1 - 1e-3));  // the limit is active
  // Output acceleration: the coupled plant driven by every command's acceleration (ZOH).
  const MimoSystem sys = discretize_zoh(to_state_space(job.coupled[0].plant), job.sample_time_s);
  const Eigen::MatrixXd y2 = simulate(sys, command_derivative(job, r, 2));
  EXPECT_LE(y2.cwiseAbs().maxCoeff(), 3000 * (1 + 1e-6));
  const Eigen::MatrixXd y2_free = simulate(sys, command_derivative(job, free, 2));
  EXPECT_GT(y2_free.cwiseAbs().maxCoeff(), 3000 * 1.05);
  EXPECT_GT(r.axes[0].metrics.rms_error, free.axes[0].metrics.rms_error);
}

TEST(CoupledLimited, ReportsAnInfeasibleLimitWithItsWindowAndSample) {
  CompensationJob job = limited(150, 50);
  // X starts moving at 10 mm/s: the initial conditions need that velocity at t = 0.
  for (Eigen::Index k = 0; k < job.axes[0].desired.size(); ++k) job.axes[0].desired(k) += 0.01 * k;
  job.limits.command.velocity() = 5;
  const CompensationResult r = compensate(job);
  ASSERT_EQ(r.solver.status, SolverStatus::kInfeasible) << r.solver.message;
  EXPECT_NE(r.solver.message.find("coupled[0]: window at sample 0: "), std::string::npos)
      << r.solver.message;
  EXPECT_NE(r.solver.message.find("limits.command.velocity on axis '"), std::string::npos)
      << r.solver.message;
}

TEST(CoupledLimited, MemoryEstimateCountsWindowsNotTheWholeNormalMatrix) {
  // Full: 3 (m n)^2 doubles for H (202 unknowns); limited: per window, m nf unknowns.
  CompensationJob job = hframe_job();
  job.spline.control_points = 801;  // many columns: the full normal matrix dominates
  const double full = estimate_memory(job).bytes;
  job.lookahead = {LookaheadMode::kLimited, 150, 50};
  const double windowed = estimate_memory(job).bytes;
  EXPECT_GT(full, 3 * 8.0 * 1602 * 1602);
  EXPECT_LT(windowed, full / 4);
}

TEST(CoupledLimited, CancelsBetweenWindows) {
  // Two calls for the axes, one before the group: the sixth comes from inside its windows.
  int calls = 0;
  std::vector<double> fractions;
  const CompensationResult r = compensate(limited(150, 50), [&](double f) {
    fractions.push_back(f);
    return ++calls < 6;
  });
  EXPECT_EQ(r.solver.status, SolverStatus::kCancelled);
  EXPECT_TRUE(r.axes.empty());
  EXPECT_EQ(calls, 6);
  const CompensationResult whole = compensate(limited(150, 50), [&](double f) {
    fractions.push_back(f);
    return true;
  });
  ASSERT_TRUE(whole.succeeded());
  EXPECT_GT(fractions.size(), 6 + 2 * 85u);  // every window of both solves reported
}

}  // namespace
}  // namespace quell
