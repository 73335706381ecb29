// C2 toolpath jobs: {"toolpath": {"gcode": "..."} | {"polyline": {...}}, "machine": {...}}
// instead of "axes", read, planned (core's path planner) and expanded into a C2 job whose axes
// are the machine's axes with a plant; and the result's "toolpath" section.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/codec/json_codec.hpp"
#include "quell/codec/limits.hpp"
#include "quell/path_planner.hpp"
#include "quell/toolpath.hpp"

namespace quell::codec {

/// A toolpath job, read and planned.
struct ToolpathJob {
  CompensationJob job;   ///< axes: the machine axes with a plant, desired = the planned path
  Toolpath toolpath;     ///< as read: moves, passthrough commands, notes
  PlannedToolpath plan;  ///< every machine axis on the job's time base
  std::vector<std::string> axis_names;  ///< the machine's axes, in its order ("x", "e", ...)
  std::vector<int> axis_index;          ///< their ToolpathAxis
  std::vector<bool> compensated;        ///< the axis has a plant (is in job.axes)
  std::string source;                   ///< "gcode" or "polyline"
};

/// True for a job with "toolpath" or "machine".
bool is_toolpath_job(const nlohmann::json& job);

/// Reads, validates (core's validate(CompensationJob) included) and plans a toolpath job.
/// Errors are InvalidInput with C2 paths ("machine.axes[2].acceleration",
/// "toolpath.polyline.points[4][1]"); G-code errors are GcodeError at "toolpath.gcode" with
/// the line and the word; a plan longer than max_samples is TooManySamples at "toolpath".
ToolpathJob read_toolpath_job(const nlohmann::json& job, const VersionedPlantResolver& resolve,
                              std::size_t max_samples = kMaxSamplesPerAxis);

/// The result's "toolpath" section: {"source", "sample_time_s", "samples", "duration_s",
/// "profile", "smoothing_samples", "max_smoothing_deviation_mm", "segments", "blends",
/// "merged_moves", "stops", "axes": [{"name", "compensated", "planned": [...]}],
/// "path_speed": [...], "passthrough": [{"line", "text", "sample"}], "notes": [...]}.
nlohmann::json toolpath_result_json(const ToolpathJob& job);

/// The command of a toolpath job's C3 result (with its "toolpath" section) as G-code: G1 moves
/// at whole multiples of the sample time within `chord_tolerance_mm` of every sample
/// (core's write_gcode), compensated axes from axes[].command (with the settle hold), carried
/// axes from toolpath.axes[].planned, passthrough commands at their samples, and a header
/// naming the job and the assumption about the machine's planner. Throws InvalidInput (field
/// "toolpath" when the result has none, "chord_tolerance_mm").
std::string result_to_gcode(const nlohmann::json& result, const std::string& job_id,
                            double chord_tolerance_mm);

}  // namespace quell::codec
