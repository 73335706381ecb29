// The path planner: per-axis limits at every sample, corner speed by junction deviation,
// tangent junctions without a stop, exact arcs and helices, E in step, tiny segments.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "quell/path_planner.hpp"
#include "quell/toolpath.hpp"
#include "slicer_data.hpp"

namespace quell {
namespace {

constexpr double kPi = std::numbers::pi;

using testing::slicer_file;

/// A printer-like machine: x, y 200 mm/s, 3000 mm/s^2, 1e5 mm/s^3; z slower; e.
MachineKinematics printer(double ts = 0.001) {
  MachineKinematics m;
  m.axes[0] = {.velocity = 200, .acceleration = 3000, .jerk = 1e5};
  m.axes[1] = {.velocity = 200, .acceleration = 2000, .jerk = 1e5};
  m.axes[2] = {.velocity = 10, .acceleration = 200, .jerk = 1e4};
  m.axes[3] = {.velocity = 60, .acceleration = 5000, .jerk = 1e6};
  m.sample_time_s = ts;
  m.junction_deviation_mm = 0.013;
  m.rapid_feed_mm_s = 150;
  return m;
}

/// Largest |backward difference of order r| / Ts^r over the samples, divided by the limit.
double worst_ratio(const Eigen::VectorXd& x, double ts, int order, double limit) {
  Eigen::VectorXd d = x;
  for (int r = 0; r < order; ++r) d = (d.tail(d.size() - 1) - d.head(d.size() - 1)).eval() / ts;
  return d.size() ? d.cwiseAbs().maxCoeff() / limit : 0.0;
}

void expect_limits_hold(const PlannedToolpath& plan, const MachineKinematics& m, bool jerk) {
  for (int i = 0; i < kToolpathAxes; ++i) {
    const AxisKinematics& k = m.axes[i];
    const double ts = plan.sample_time_s;
    SCOPED_TRACE(toolpath_axis_name(i));
    EXPECT_LE(worst_ratio(plan.position[i], ts, 1, k.velocity), 1 + 1e-9);
    EXPECT_LE(worst_ratio(plan.position[i], ts, 2, k.acceleration), 1 + 1e-6);
    if (jerk) {
      EXPECT_LE(worst_ratio(plan.position[i], ts, 3, *k.jerk), 1 + 1e-6);
    }
  }
}

Eigen::Vector3d at(const PlannedToolpath& plan, Eigen::Index k) {
  return {plan.position[0](k), plan.position[1](k), plan.position[2](k)};
}

double distance_to_samples(const PlannedToolpath& plan, const Eigen::Vector3d& p) {
  double best = INFINITY;
  for (Eigen::Index k = 0; k < plan.path_speed.size(); ++k)
    best = std::min(best, (at(plan, k) - p).norm());
  return best;
}

TEST(PathPlanner, SlicerDiscKeepsEveryAxisLimitAtEverySample) {
  const Toolpath path = read_gcode(slicer_file());
  for (const FeedProfile profile : {FeedProfile::kTrapezoid, FeedProfile::kSCurve}) {
    MachineKinematics m = printer();
    m.profile = profile;
    const PlannedToolpath plan = plan_toolpath(path, m);
    SCOPED_TRACE(profile == FeedProfile::kSCurve ? "s-curve" : "trapezoid");
    ASSERT_GT(plan.samples(), 1000u);
    expect_limits_hold(plan, m, profile == FeedProfile::kSCurve);
    // It ends where the program ends, E included, and at rest.
    const Eigen::Index last = plan.path_speed.size() - 1;
    for (int i = 0; i < kToolpathAxes; ++i)
      EXPECT_NEAR(plan.position[i](last), path.moves.back().end[i], 1e-9);
    EXPECT_NEAR(plan.path_speed(last), 0, 1e-9);
    EXPECT_GT(plan.blends, 200u);
    if (profile == FeedProfile::kSCurve) {
      // K = ceil(2 a / (j Ts)) over the moving axes: x gives 2 * 3000 / (1e5 * 1e-3) = 60,
      // z 2 * 200 / (1e4 * 1e-3) = 40, e 10; made odd: 61.
      EXPECT_EQ(plan.smoothing_samples, 61);
      EXPECT_GT(plan.max_smoothing_deviation_mm, 0);
    }
  }
}

TEST(PathPlanner, SlicerDiscPassesEveryVertexWithinTheJunctionDeviation) {
  const Toolpath path = read_gcode(slicer_file());
  const MachineKinematics m = printer(0.0005);
  const PlannedToolpath plan = plan_toolpath(path, m);
  // A vertex is cut by its blend by at most delta; a merged one is off by the merge tolerance;
  // the samples are at most v Ts apart (half of that to the nearest).
  const double allowed = m.junction_deviation_mm + m.merge_tolerance_mm + 0.5 * 150 * 0.0005;
  for (const ToolpathMove& move : path.moves) {
    const Eigen::Vector3d p(move.end[0], move.end[1], move.end[2]);
    ASSERT_LE(distance_to_samples(plan, p), allowed) << "line " << move.line;
  }
}

/// Path speed at the sample nearest to p.
double speed_near(const PlannedToolpath& plan, const Eigen::Vector3d& p) {
  Eigen::Index best = 0;
  for (Eigen::Index k = 0; k < plan.path_speed.size(); ++k)
    if ((at(plan, k) - p).norm() < (at(plan, best) - p).norm()) best = k;
  return plan.path_speed(best);
}

MachineKinematics plain_xy(double a_x, double a_y, double delta) {
  MachineKinematics m;
  m.axes[0] = {.velocity = 500, .acceleration = a_x};
  m.axes[1] = {.velocity = 500, .acceleration = a_y};
  m.axes[2] = {.velocity = 500, .acceleration = 1000};
  m.axes[3] = {.velocity = 500, .acceleration = 1000};
  m.sample_time_s = 1e-4;
  m.junction_deviation_mm = delta;
  return m;
}

TEST(PathPlanner, CornerSpeedIsTheJunctionDeviationFormula) {
  // Corners of a polyline at 200 mm/s: theta is the angle between the reversed incoming and
  // the outgoing direction; v = sqrt(a delta sin(theta/2) / (1 - sin(theta/2))) with a the
  // smaller of the two axes' accelerations (the blend's centripetal acceleration has a
  // component of up to its full size on each in-plane axis).
  const double delta = 0.05, a = 500;
  for (const double theta_deg : {45.0, 90.0, 135.0}) {
    const double theta = theta_deg * kPi / 180;
    const double phi = kPi - theta;  // turning angle
    const ToolpathPoint corner{50, 0, 0, 0};
    const ToolpathPoint end{50 + 50 * std::cos(phi), 50 * std::sin(phi), 0, 0};
    const Toolpath path = toolpath_from_polyline({{0, 0, 0, 0}, corner, end}, 200);
    const PlannedToolpath plan = plan_toolpath(path, plain_xy(1000, a, delta));
    const double s = std::sin(theta / 2);
    const double expected = std::sqrt(a * delta * s / (1 - s));
    SCOPED_TRACE(theta_deg);
    // The slowest point of the corner's middle (the path's own start and end excluded).
    const Eigen::Index n = plan.path_speed.size();
    double slowest = INFINITY;
    for (Eigen::Index k = n / 4; k < 3 * n / 4; ++k)
      slowest = std::min(slowest, plan.path_speed(k));
    EXPECT_NEAR(slowest, expected, 1e-9 * expected);
    // and the blend passes delta from the corner.
    EXPECT_NEAR(distance_to_samples(plan, {50, 0, 0}), delta, expected * 1e-4);
  }
}

TEST(PathPlanner, KlipperSquareCornerVelocityIsTheSameModel) {
  // Klipper: delta = v_sq^2 (sqrt 2 - 1) / a, so a 90 degree corner is taken at v_sq.
  const double a = 2000, v_sq = 5;
  const Toolpath path = toolpath_from_polyline({{0, 0, 0, 0}, {30, 0, 0, 0}, {30, 30, 0, 0}}, 100);
  const PlannedToolpath plan =
      plan_toolpath(path, plain_xy(a, a, v_sq * v_sq * (std::sqrt(2.0) - 1) / a));
  EXPECT_NEAR(speed_near(plan, {30, 0, 0}), v_sq, 1e-9);
}

TEST(PathPlanner, TangentJunctionsDoNotStop) {
  // A line into a tangent counter-clockwise quarter arc (centre (10, 5), radius 5) into a
  // tangent line, 100 mm/s. The arc's cap is sqrt(a R) = sqrt(1000 * 5) = 70.71 mm/s.
  const Toolpath path = read_gcode("G0 X0 Y0\nG1 X10 Y0 F6000\nG3 X15 Y5 I0 J5\nG1 X15 Y15\n");
  const PlannedToolpath plan = plan_toolpath(path, plain_xy(1000, 1000, 0.013));
  const double cap = std::sqrt(1000.0 * 5);
  EXPECT_NEAR(speed_near(plan, {10, 0, 0}), cap, 0.01 * cap);
  EXPECT_NEAR(speed_near(plan, {15, 5, 0}), cap, 0.01 * cap);
  EXPECT_EQ(plan.blends, 0u);
  // Slow only where the path starts and ends: after the first millisecond (a Ts-sized step
  // of 0.1 mm/s each) and before the last, never under 1 mm/s.
  const Eigen::Index n = plan.path_speed.size();
  const auto first_move_end = static_cast<Eigen::Index>(plan.move_end_sample[0]);
  for (Eigen::Index k = first_move_end + 20; k < n - 20; ++k)
    ASSERT_GT(plan.path_speed(k), 1.0) << k << " of " << n;
  expect_limits_hold(plan, plain_xy(1000, 1000, 0.013), false);
}

TEST(PathPlanner, ReversalStops) {
  const Toolpath path = toolpath_from_polyline({{0, 0, 0, 0}, {10, 0, 0, 0}, {0, 0, 0, 0}}, 100);
  const PlannedToolpath plan = plan_toolpath(path, plain_xy(1000, 1000, 0.05));
  EXPECT_LE(speed_near(plan, {10, 0, 0}), 1000 * 1e-4 + 1e-9);  // within a sample of 0
  EXPECT_EQ(plan.blends, 0u);
}

TEST(PathPlanner, ArcsAndHelicesAreExact) {
  // A full circle of radius 10 about (0, 0) and then two helix turns of radius 10 rising 5.
  const Toolpath path =
      read_gcode("G0 X10 Y0 Z0\nG2 X10 Y0 I-10 J0 F6000\nG3 X10 Y0 Z5 I-10 J0 P2\n");
  MachineKinematics m = plain_xy(2000, 2000, 0.013);
  const PlannedToolpath plan = plan_toolpath(path, m);
  for (Eigen::Index k = 0; k < plan.path_speed.size(); ++k) {
    const Eigen::Vector3d p = at(plan, k);
    if (k >= static_cast<Eigen::Index>(plan.move_end_sample[0])) {
      ASSERT_NEAR(std::hypot(p.x(), p.y()), 10, 1e-9) << k;
    }
    // On the helix, height = 5 * (angle turned) / (4 pi): the angle from the samples'
    // unwrapped atan2 is checked through the speed split: |v_z| / |v_xy| = 5 / (40 pi).
  }
  // Centripetal limit: v^2 / R <= a on each axis, so v <= sqrt(2000 * 10) = 141.4 mm/s.
  EXPECT_LE(plan.path_speed.maxCoeff(), std::sqrt(2000.0 * 10) * (1 + 1e-9));
  const Eigen::Index a = plan.move_end_sample[1] + 100, b = plan.move_end_sample[2] - 100;
  for (Eigen::Index k = a; k < b; ++k) {
    const double vz = (plan.position[2](k + 1) - plan.position[2](k)) / m.sample_time_s;
    const double vxy = std::hypot(plan.position[0](k + 1) - plan.position[0](k),
                                  plan.position[1](k + 1) - plan.position[1](k)) /
                       m.sample_time_s;
    ASSERT_NEAR(vz / vxy, 5 / (40 * kPi), 1e-6) << k;
  }
  EXPECT_NEAR(plan.position[2](plan.path_speed.size() - 1), 5, 1e-12);
  expect_limits_hold(plan, m, false);
}

TEST(PathPlanner, KinksAtArcsKeepTheLimits) {
  // Non-tangent junctions at arcs are not blended: the line (+x) meets a clockwise half
  // circle that starts upwards (+y), which ends downwards into a line going +x: two 90 degree
  // kinks, taken at a speed whose velocity jump fits in the sampled acceleration limit.
  const Toolpath path = read_gcode("G0 X0 Y0\nG1 X10 F6000 E1\nG2 X20 Y0 I5 J0 E2\nG1 X30 E2.5\n");
  MachineKinematics m = plain_xy(2000, 2000, 0.013);
  const PlannedToolpath plan = plan_toolpath(path, m);
  EXPECT_EQ(plan.blends, 0u);
  expect_limits_hold(plan, m, false);
  // Through the first kink at a_i Ts / (2 |jump|) = 2000 * 1e-4 / 2 = 0.1 mm/s (jump 1 on x, y).
  const auto kink = static_cast<Eigen::Index>(plan.move_end_sample[1]);
  // The samples miss the junction by up to Ts, at the half acceleration planned around it.
  EXPECT_LE(plan.path_speed.segment(kink - 20, 40).minCoeff(), 0.1 + 0.5 * 2000 * 1e-4);
}

TEST(PathPlanner, ExtruderStaysInStepWithThePath) {
  // E = x / 10 along the line: at every sample, whatever the speed.
  const Toolpath path = read_gcode("G1 X10 E1 F3000\n");
  const PlannedToolpath plan = plan_toolpath(path, printer());
  for (Eigen::Index k = 0; k < plan.path_speed.size(); ++k)
    ASSERT_NEAR(plan.position[3](k), plan.position[0](k) / 10, 1e-12) << k;
}

TEST(PathPlanner, ThousandsOfTinySegmentsDoNotStall) {
  // A circle of radius 10 as 3600 chords of 0.1 degree (17 um each) at 100 mm/s: without
  // merging and look-ahead each would start and stop. Expected time: the length 62.83 mm at
  // 100 mm/s plus one speed-up-and-down ramp v / a = 100 / 2000 s, plus the blend of the
  // 90 degree corner from the rapid (0.05 mm at 7.8 mm/s: 6 ms); a stall per move would take
  // seconds (3.6 s before short lines were merged and blends allowed to meet).
  std::string program = "G0 X10 Y0\nG1 F6000\n";
  for (int k = 1; k <= 3600; ++k) {
    const double phi = 2 * kPi * k / 3600;
    program += "G1 X" + std::to_string(10 * std::cos(phi)) + " Y" +
               std::to_string(10 * std::sin(phi)) + "\n";
  }
  const Toolpath path = read_gcode(program);
  MachineKinematics m = printer();
  const PlannedToolpath plan = plan_toolpath(path, m);
  EXPECT_GT(plan.merged_moves, 1000u);
  const double rapid = plan.move_end_sample[0] * m.sample_time_s;
  EXPECT_LT(plan.duration_s - rapid, 2 * kPi * 10 / 100 + 100.0 / 2000 + 0.02);
  expect_limits_hold(plan, m, false);
}

TEST(PathPlanner, DwellAndBudget) {
  const Toolpath path = read_gcode("G1 X1 F600\nG4 P500\nG1 X2\n");
  const PlannedToolpath plan = plan_toolpath(path, printer());
  // Two 1 mm moves from rest to rest at 10 mm/s plus 0.5 s.
  EXPECT_GT(plan.duration_s, 0.5 + 2 * 0.1);
  const auto pause_start = static_cast<Eigen::Index>(plan.move_end_sample[0]);
  EXPECT_EQ(plan.path_speed.segment(pause_start + 1, 450).maxCoeff(), 0);
  MachineKinematics tight = printer();
  tight.max_samples = 100;
  EXPECT_THROW(plan_toolpath(path, tight), TooManySamples);
  MachineKinematics no_jerk = printer();
  no_jerk.profile = FeedProfile::kSCurve;
  no_jerk.axes[0].jerk.reset();
  try {
    plan_toolpath(path, no_jerk);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "axes.x.jerk");
  }
}

}  // namespace
}  // namespace quell
