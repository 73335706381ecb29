// plan_toolpath: validation, then segments -> profile -> optional S-curve.
#include "quell/path_planner.hpp"

#include <cmath>

#include "path_segments.hpp"

namespace quell {
namespace {

void positive(double value, const std::string& field, const char* unit) {
  if (!(std::isfinite(value) && value > 0))
    throw InvalidInput(field, std::string("must be a number > 0 ") + unit);
}

}  // namespace

void validate(const MachineKinematics& machine, const Toolpath& path) {
  positive(machine.sample_time_s, "sample_time_s", "s");
  if (!(std::isfinite(machine.junction_deviation_mm) && machine.junction_deviation_mm >= 0))
    throw InvalidInput("junction_deviation_mm", "must be a number >= 0 mm");
  if (!(std::isfinite(machine.rapid_feed_mm_s) && machine.rapid_feed_mm_s >= 0))
    throw InvalidInput("rapid_feed_mm_s", "must be a number >= 0 mm/s (0: the axes' limits)");
  if (!(std::isfinite(machine.merge_length_mm) && machine.merge_length_mm >= 0))
    throw InvalidInput("merge_length_mm", "must be a number >= 0 mm");
  if (!(std::isfinite(machine.merge_tolerance_mm) && machine.merge_tolerance_mm >= 0))
    throw InvalidInput("merge_tolerance_mm", "must be a number >= 0 mm");
  for (int i = 0; i < kToolpathAxes; ++i) {
    if (!path.axis_used[i]) continue;
    const AxisKinematics& axis = machine.axes[i];
    const std::string at = std::string("axes.") + toolpath_axis_name(i);
    positive(axis.velocity, at + ".velocity", "mm/s");
    positive(axis.acceleration, at + ".acceleration", "mm/s^2");
    if (axis.jerk) positive(*axis.jerk, at + ".jerk", "mm/s^3");
    if (machine.profile == FeedProfile::kSCurve && !axis.jerk)
      throw InvalidInput(at + ".jerk", "profile s_curve needs a jerk limit on every moving axis");
  }
}

PlannedToolpath plan_toolpath(const Toolpath& path, const MachineKinematics& machine) {
  validate(machine, path);
  PlannedToolpath plan;
  plan.sample_time_s = machine.sample_time_s;
  plan.profile = machine.profile;
  const std::vector<detail::PathSegment> segments = detail::build_segments(path, machine, plan);
  detail::sample_profile(segments, path, machine, plan);
  if (machine.profile == FeedProfile::kSCurve) detail::smooth_s_curve(path, machine, plan);
  if (plan.merged_moves > 0) {
    plan.notes.push_back(std::to_string(plan.merged_moves) +
                         " short moves merged into their neighbours (within " +
                         std::to_string(machine.merge_tolerance_mm) + " mm)");
  }
  return plan;
}

}  // namespace quell
