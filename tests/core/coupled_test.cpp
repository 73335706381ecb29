// Claim 11: joint FBS of a coupled axis group against the dense numpy reference
// (tests/reference/coupled_reference.py: a representative H-frame with a racking mode).
#include <gtest/gtest.h>

#include "coupled_job.hpp"
#include "quell/error.hpp"
#include "quell/job.hpp"
#include "quell/mimo.hpp"
#include "reference.hpp"

namespace quell {
namespace {

using testing::hframe_job;
using testing::read_json;
using testing::to_vector;

const nlohmann::json& coupled_reference() {
  static const nlohmann::json ref =
      read_json(std::string(QUELL_REFERENCE_DIR) + "/coupled_reference.json");
  return ref;
}

double rel_diff(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

TEST(Coupled, JointSolveEqualsDenseReference) {
  const CompensationResult r = compensate(hframe_job());
  ASSERT_TRUE(r.succeeded()) << r.solver.message;
  ASSERT_EQ(r.axes.size(), 2u);
  const auto& ref = coupled_reference().at("axes");
  for (std::size_t a = 0; a < 2; ++a) {
    const AxisResult& axis = r.axes[a];
    SCOPED_TRACE(axis.name);
    EXPECT_LT(rel_diff(axis.control_points, to_vector(ref[a].at("control_points"))), 1e-6);
    EXPECT_LT(rel_diff(axis.predicted_output, to_vector(ref[a].at("predicted_output"))), 1e-6);
    EXPECT_NEAR(axis.metrics.rms_error, ref[a].at("rms_error").get<double>(),
                1e-6 * ref[a].at("rms_error").get<double>() + 1e-12);
    EXPECT_NEAR(axis.metrics.uncompensated_rms_error,
                ref[a].at("uncompensated_rms_error").get<double>(), 1e-9);
    // Per-axis FBS (each axis on its diagonal channel) through the coupled plant.
    const PerAxisFbsMetrics& per_axis = r.coupled.at(0).per_axis_fbs.at(a);
    EXPECT_EQ(per_axis.axis, axis.name);
    EXPECT_NEAR(per_axis.rms_error, ref[a].at("per_axis_fbs_rms_error").get<double>(),
                1e-6 * ref[a].at("per_axis_fbs_rms_error").get<double>());
    EXPECT_NEAR(per_axis.max_error, ref[a].at("per_axis_fbs_max_error").get<double>(),
                1e-6 * ref[a].at("per_axis_fbs_max_error").get<double>());
  }
  // The racking mode moves Y with X's command: per-axis FBS cannot see it, the joint solve
  // removes it (reference: y 0.0138 -> 0.000107 RMS).
  EXPECT_LT(r.axes[1].metrics.rms_error, r.coupled[0].per_axis_fbs[1].rms_error / 50);
  EXPECT_LT(r.axes[0].metrics.rms_error, r.coupled[0].per_axis_fbs[0].rms_error);
  const auto& cross = coupled_reference().at("cross_coupling");
  ASSERT_EQ(r.coupled[0].cross_coupling.size(), 2u);
  for (const CouplingTerm& t : r.coupled[0].cross_coupling) {
    const auto& want = cross.at(t.output + "_from_" + t.input);
    EXPECT_NEAR(t.rms, want.at("rms").get<double>(), 1e-6 * want.at("rms").get<double>());
    EXPECT_NEAR(t.peak, want.at("peak").get<double>(), 1e-6 * want.at("peak").get<double>());
  }
}

// A modal MIMO plant whose modes each touch one axis is two independent axes: the joint solve
// must reproduce the plain per-axis solve on the equivalent SISO modal plants.
TEST(Coupled, DecoupledModalGroupEqualsPerAxisSolve) {
  CompensationJob coupled = hframe_job();
  CompensationJob plain = coupled;
  const double wx = 2 * M_PI * 30, wy = 2 * M_PI * 18;
  MimoModalModel modal;
  modal.modes.push_back({30, 0.05, Eigen::Vector2d(wx * wx, 0), Eigen::Vector2d(1, 0), {}});
  modal.modes.push_back({18, 0.07, Eigen::Vector2d(0, wy * wy), Eigen::Vector2d(0, 1), {}});
  coupled.coupled[0].plant = modal;
  plain.coupled.clear();
  plain.axes[0].plant = ModalModel{{{30, 0.05, wx * wx, 0}}};
  plain.axes[1].plant = ModalModel{{{18, 0.07, wy * wy, 0}}};
  plain.limits.command.velocity() = coupled.limits.command.velocity() = 400;
  const CompensationResult a = compensate(coupled), b = compensate(plain);
  ASSERT_TRUE(a.succeeded()) << a.solver.message;
  ASSERT_TRUE(b.succeeded()) << b.solver.message;
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_LT(rel_diff(a.axes[k].control_points, b.axes[k].control_points), 1e-6);
    EXPECT_LE(a.axes[k].metrics.command_peak.velocity, 400 * (1 + 1e-6));
  }
  EXPECT_GT(b.axes[0].metrics.uncompensated_command_peak.velocity, 0);
  for (const CouplingTerm& t : a.coupled[0].cross_coupling) EXPECT_EQ(t.peak, 0.0);
}

TEST(Coupled, JointCommandAndOutputLimitsHold) {
  CompensationJob job = hframe_job();
  const CompensationResult free = compensate(job);
  ASSERT_TRUE(free.succeeded());
  const double v = 0.8 * free.axes[0].metrics.command_peak.velocity;
  job.limits.command.velocity() = v;
  const CompensationResult r = compensate(job);
  ASSERT_TRUE(r.succeeded()) << r.solver.message;
  for (const AxisResult& axis : r.axes)
    EXPECT_LE(axis.metrics.command_peak.velocity, v * (1 + 1e-6)) << axis.name;
  EXPECT_GT(r.axes[0].metrics.rms_error, free.axes[0].metrics.rms_error);
  // Output acceleration through the coupled outputs, checked by finite differences.
  job.limits.command.velocity().reset();
  job.limits.output.acceleration() = 3000;
  const CompensationResult o = compensate(job);
  ASSERT_TRUE(o.succeeded()) << o.solver.message;
  for (const AxisResult& axis : o.axes) {
    const Eigen::VectorXd& y = axis.predicted_output;
    double peak = 0;
    for (Eigen::Index k = 1; k + 1 < y.size(); ++k)
      peak = std::max(peak, std::abs(y(k + 1) - 2 * y(k) + y(k - 1)) / 1e-6);
    EXPECT_LE(peak, 3000 * 1.02) << axis.name;  // N~_2 p vs second differences of y
  }
}

TEST(Coupled, RefusesBadGroupsWithTheirField) {
  const auto field_of = [](const CompensationJob& job) {
    try {
      validate(job);
    } catch (const InvalidInput& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  CompensationJob job = hframe_job();
  const ModalModel stage{{{20, 0.1, 4 * M_PI * M_PI * 400, 0}}};
  job.axes[1].plant = stage;  // "y" leaves the group: it needs its own plant
  job.coupled[0].axes = {"x", "z"};
  EXPECT_EQ(field_of(job), "coupled[0].axes[1]");
  job.coupled[0].axes = {"x"};
  EXPECT_EQ(field_of(job), "coupled[0].axes");
  job = hframe_job();
  job.coupled.push_back(job.coupled[0]);
  EXPECT_EQ(field_of(job), "coupled[1].axes[0]");
  job = hframe_job();
  std::get<MimoStateSpaceModel>(job.coupled[0].plant).b.conservativeResize(6, 1);
  EXPECT_EQ(field_of(job), "coupled[0].plant.model.b");
  job = hframe_job();
  std::get<MimoStateSpaceModel>(job.coupled[0].plant).a(0, 0) = 50;  // unstable
  EXPECT_EQ(field_of(job), "coupled[0].plant.model");
  job = hframe_job();
  job.lookahead = {LookaheadMode::kLimited, 20, 10};  // a column's support is 64 samples
  EXPECT_EQ(field_of(job), "lookahead.window_samples");
  job.lookahead = {LookaheadMode::kLimited, 200, 50};
  EXPECT_EQ(field_of(job), "(accepted)");
  job = hframe_job();
  job.compare = {"zv"};
  EXPECT_EQ(field_of(job), "compare");
  EXPECT_EQ(field_of(hframe_job()), "(accepted)");
  EXPECT_EQ(estimate_memory(hframe_job()).field, "coupled");
}

}  // namespace
}  // namespace quell
