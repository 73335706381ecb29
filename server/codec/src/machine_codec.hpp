// C2 "machine": the axes of a toolpath job with their plants and limits, and the planner's
// settings.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "json_node.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/path_planner.hpp"
#include "quell/toolpath.hpp"

namespace quell::codec::detail {

struct MachineAxis {
  std::string name;                 ///< "x", "y", "z" or "e"
  int index = 0;                    ///< its ToolpathAxis
  std::optional<PlantModel> plant;  ///< compensated when given
};

struct Machine {
  std::vector<MachineAxis> axes;  ///< in the order the job lists them
  MachineKinematics kinematics;
  GcodeReadOptions reader;
};

/// machine {sample_time_s, axes: [{name, plant | plant_id (+ plant_version), velocity,
/// acceleration, jerk?, travel? [min, max], home?}], junction_deviation_mm?, rapid_feed_mm_s?,
/// profile? "trapezoid" | "s_curve", merge_length_mm?, merge_tolerance_mm?, arc_tolerance_mm?}.
Machine read_machine(const JsonNode& machine, const VersionedPlantResolver& resolve);

}  // namespace quell::codec::detail
