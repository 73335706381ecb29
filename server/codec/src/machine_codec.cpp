#include "machine_codec.hpp"

#include "job_sections.hpp"
#include "quell/codec/limits.hpp"

namespace quell::codec::detail {
namespace {

int axis_index(const JsonNode& name_node, const std::string& name) {
  for (int a = 0; a < kToolpathAxes; ++a)
    if (name == toolpath_axis_name(a)) return a;
  name_node.fail("unknown machine axis '" + name + "' (allowed: x, y, z, e)");
}

void read_limits(const JsonNode& axis, AxisKinematics& kinematics) {
  kinematics.velocity = axis.required("velocity").positive_number();
  kinematics.acceleration = axis.required("acceleration").positive_number();
  if (const auto jerk = axis.optional("jerk")) kinematics.jerk = jerk->positive_number();
}

std::optional<AxisTravel> read_travel(const JsonNode& axis) {
  const auto travel = axis.optional("travel");
  if (!travel) return std::nullopt;
  if (travel->expect_array(2) != 2) travel->fail("expected [min, max] in mm");
  const AxisTravel t{.min = travel->number_at(0), .max = travel->number_at(1)};
  if (!(t.min < t.max)) travel->fail("min must be less than max");
  return t;
}

}  // namespace

Machine read_machine(const JsonNode& machine, const VersionedPlantResolver& resolve) {
  machine.expect_object({"sample_time_s", "axes", "junction_deviation_mm", "rapid_feed_mm_s",
                         "profile", "merge_length_mm", "merge_tolerance_mm", "arc_tolerance_mm"});
  Machine result;
  MachineKinematics& k = result.kinematics;
  k.sample_time_s = machine.required("sample_time_s").positive_number();
  if (const auto v = machine.optional("junction_deviation_mm"))
    k.junction_deviation_mm = v->non_negative_number();
  if (const auto v = machine.optional("rapid_feed_mm_s")) k.rapid_feed_mm_s = v->positive_number();
  if (const auto v = machine.optional("merge_length_mm"))
    k.merge_length_mm = v->non_negative_number();
  if (const auto v = machine.optional("merge_tolerance_mm"))
    k.merge_tolerance_mm = v->non_negative_number();
  if (const auto v = machine.optional("arc_tolerance_mm"))
    result.reader.arc_tolerance_mm = v->positive_number();
  if (const auto profile = machine.optional("profile")) {
    const std::string name = profile->string(kMaxNameLength);
    if (name == "trapezoid") {
      k.profile = FeedProfile::kTrapezoid;
    } else if (name == "s_curve") {
      k.profile = FeedProfile::kSCurve;
    } else {
      profile->fail("unknown profile '" + name + "' (allowed: trapezoid, s_curve)");
    }
  }
  result.reader.axis_present.fill(false);
  const JsonNode axes = machine.required("axes");
  const std::size_t count = axes.expect_array(kToolpathAxes);
  for (std::size_t i = 0; i < count; ++i) {
    const JsonNode axis = axes.element(i);
    axis.expect_object({"name", "plant", "plant_id", "plant_version", "velocity", "acceleration",
                        "jerk", "travel", "home"});
    const JsonNode name_node = axis.required("name");
    MachineAxis entry{.name = name_node.string(kMaxNameLength)};
    entry.index = axis_index(name_node, entry.name);
    if (result.reader.axis_present[entry.index])
      name_node.fail("axis '" + entry.name + "' is listed twice");
    result.reader.axis_present[entry.index] = true;
    read_limits(axis, k.axes[entry.index]);
    result.reader.travel[entry.index] = read_travel(axis);
    if (const auto home = axis.optional("home")) result.reader.home[entry.index] = home->number();
    if (axis.has("plant") || axis.has("plant_id")) entry.plant = read_axis_plant(axis, resolve);
    result.axes.push_back(std::move(entry));
  }
  bool any_plant = false;
  for (const MachineAxis& axis : result.axes) any_plant = any_plant || axis.plant.has_value();
  if (!any_plant) axes.fail("at least one axis needs a plant (plant or plant_id) to compensate");
  return result;
}

}  // namespace quell::codec::detail
