// C2 toolpath jobs: read the toolpath, plan it on the machine, expand into per-axis desired.
#include "quell/codec/toolpath_codec.hpp"

#include <cmath>

#include "job_sections.hpp"
#include "json_node.hpp"
#include "machine_codec.hpp"

namespace quell::codec {
namespace {

using detail::JsonNode;
using nlohmann::json;

/// G-code text is bounded by the request body; this only stops absurd documents.
constexpr std::size_t kMaxGcodeBytes = std::size_t{1} << 30;
/// Defaults of a toolpath job that gives no spline / look-ahead: knots every 10 ms, and a
/// limited look-ahead of 40 knot spans committing half (a toolpath can be minutes long).
constexpr double kDefaultKnotSpacingS = 0.01;
constexpr int kDefaultWindowSpans = 40;
/// A toolpath ends at rest: without a hold after it the command has no room to settle the axes
/// (on the seed X stage its last samples asked for 15 times the planned acceleration).
constexpr double kDefaultSettleS = 0.3;

Toolpath read_polyline(const JsonNode& polyline, const GcodeReadOptions& options) {
  polyline.expect_object({"points", "feed"});
  const JsonNode points = polyline.required("points");
  const std::size_t count = points.expect_array(kMaxSamplesPerAxis);
  std::vector<ToolpathPoint> parsed(count);
  for (std::size_t i = 0; i < count; ++i) {
    const JsonNode point = points.element(i);
    const std::size_t size = point.expect_array(kToolpathAxes);
    if (size < 3) point.fail("expected [x, y, z] or [x, y, z, e] in mm");
    parsed[i] = options.home;
    for (std::size_t a = 0; a < size; ++a) parsed[i][a] = point.number_at(a);
  }
  const double feed = polyline.required("feed").positive_number();
  try {
    return toolpath_from_polyline(parsed, feed, options);
  } catch (const InvalidInput& error) {
    throw error.at(polyline.path());
  }
}

Toolpath read_toolpath(const JsonNode& toolpath, const GcodeReadOptions& options,
                       std::string& source) {
  toolpath.expect_object({"gcode", "polyline"});
  const auto gcode = toolpath.optional("gcode");
  const auto polyline = toolpath.optional("polyline");
  if (bool(gcode) == bool(polyline)) toolpath.fail("give exactly one of gcode and polyline");
  if (polyline) {
    source = "polyline";
    return read_polyline(*polyline, options);
  }
  source = "gcode";
  const std::string text = gcode->string(kMaxGcodeBytes);
  try {
    return read_gcode(text, options);
  } catch (const GcodeError& error) {
    throw error.at(gcode->path());
  }
}

/// "axes.x.jerk" (the planner's path) -> "machine.axes[2].jerk".
InvalidInput machine_error(const InvalidInput& error, const ToolpathJob& job) {
  const std::string& field = error.field();
  for (std::size_t i = 0; i < job.axis_names.size(); ++i) {
    const std::string prefix = "axes." + job.axis_names[i];
    if (field.rfind(prefix, 0) == 0) {
      return InvalidInput("machine." + indexed("axes", i) + field.substr(prefix.size()),
                          error.problem());
    }
  }
  return error.at("machine");
}

void apply_defaults(const JsonNode& root, CompensationJob& job) {
  if (!root.has("settle_s")) job.settle_s = kDefaultSettleS;
  if (!root.has("spline")) {
    job.spline.knot_spacing_samples =
        std::max(1.0, std::round(kDefaultKnotSpacingS / job.sample_time_s));
  }
  if (!root.has("lookahead") && job.spline.knot_spacing_samples) {
    const int window = static_cast<int>(kDefaultWindowSpans * *job.spline.knot_spacing_samples);
    job.lookahead = {
        .mode = LookaheadMode::kLimited, .window_samples = window, .commit_samples = window / 2};
  }
}

}  // namespace

bool is_toolpath_job(const json& job) {
  return job.is_object() && (job.contains("toolpath") || job.contains("machine"));
}

ToolpathJob read_toolpath_job(const json& body, const VersionedPlantResolver& resolve,
                              std::size_t max_samples) {
  const JsonNode root(body, "");
  if (root.has("axes")) {
    root.required("axes").fail(
        "give either axes (a desired trajectory per axis) or toolpath "
        "with machine, not both");
  }
  root.expect_object({"toolpath", "machine", "sample_time_s", "spline", "limits",
                      "initial_conditions", "tracking_weights", "settle_s", "lookahead", "compare",
                      "objective"});
  const detail::Machine machine = detail::read_machine(root.required("machine"), resolve);
  ToolpathJob result;
  for (const detail::MachineAxis& axis : machine.axes) {
    result.axis_names.push_back(axis.name);
    result.axis_index.push_back(axis.index);
    result.compensated.push_back(axis.plant.has_value());
  }
  const double ts = machine.kinematics.sample_time_s;
  if (const auto given = root.optional("sample_time_s")) {
    if (given->positive_number() != ts)
      given->fail("differs from machine.sample_time_s (leave it out for toolpath jobs)");
  }
  result.toolpath = read_toolpath(root.required("toolpath"), machine.reader, result.source);
  MachineKinematics kinematics = machine.kinematics;
  kinematics.max_samples = max_samples;
  try {
    result.plan = plan_toolpath(result.toolpath, kinematics);
  } catch (const TooManySamples& error) {
    throw TooManySamples("toolpath",
                         error.problem() + " (machine.sample_time_s = " + json(ts).dump() + " s)");
  } catch (const InvalidInput& error) {
    throw machine_error(error, result);
  }
  CompensationJob& job = result.job;
  job.sample_time_s = ts;
  for (const detail::MachineAxis& axis : machine.axes) {
    if (!axis.plant) continue;
    job.axes.push_back(
        {.name = axis.name, .desired = result.plan.position[axis.index], .plant = *axis.plant});
  }
  detail::read_job_options(root, job);
  apply_defaults(root, job);
  detail::check_problem_size(root, job);
  return result;
}

json toolpath_result_json(const ToolpathJob& job) {
  const PlannedToolpath& plan = job.plan;
  const auto series = [](const Eigen::VectorXd& v) {
    return json(std::vector<double>(v.data(), v.data() + v.size()));
  };
  json axes = json::array();
  for (std::size_t i = 0; i < job.axis_names.size(); ++i) {
    axes.push_back({{"name", job.axis_names[i]},
                    {"compensated", bool(job.compensated[i])},
                    {"planned", series(plan.position[job.axis_index[i]])}});
  }
  json passthrough = json::array();
  for (const PassthroughCommand& c : job.toolpath.passthrough) {
    std::size_t sample = 0;
    if (c.before_move > 0 && c.before_move <= plan.move_end_sample.size())
      sample = plan.move_end_sample[c.before_move - 1];
    passthrough.push_back({{"line", c.line}, {"text", c.text}, {"sample", sample}});
  }
  json notes = json::array();
  for (const std::string& note : job.toolpath.notes) notes.push_back(note);
  for (const std::string& note : plan.notes) notes.push_back(note);
  return {{"source", job.source},
          {"sample_time_s", plan.sample_time_s},
          {"samples", plan.samples()},
          {"duration_s", plan.duration_s},
          {"profile", plan.profile == FeedProfile::kSCurve ? "s_curve" : "trapezoid"},
          {"smoothing_samples", plan.smoothing_samples},
          {"max_smoothing_deviation_mm", plan.max_smoothing_deviation_mm},
          {"segments", plan.segments},
          {"blends", plan.blends},
          {"merged_moves", plan.merged_moves},
          {"stops", plan.stops},
          {"moves", job.toolpath.moves.size()},
          {"axes", std::move(axes)},
          {"path_speed", series(plan.path_speed)},
          {"passthrough", std::move(passthrough)},
          {"notes", std::move(notes)}};
}

}  // namespace quell::codec
