// quell::CompensationResult -> C3 result JSON.
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "coupled_codec.hpp"
#include "quell/codec/enums.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/measurement_codec.hpp"
#include "quell/codec/shortest_double.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;

// nlohmann prints doubles with the shortest text that parses back to the same value.
json series_to_json(const Eigen::VectorXd& values) {
  return json(std::vector<double>(values.data(), values.data() + values.size()));
}

json peaks_to_json(const DerivativePeaks& peaks) {
  return {{"velocity", peaks.velocity}, {"acceleration", peaks.acceleration}, {"jerk", peaks.jerk}};
}

json metrics_to_json(const AxisMetrics& metrics) {
  return {{"rms_error", metrics.rms_error},
          {"max_error", metrics.max_error},
          {"uncompensated_rms_error", metrics.uncompensated_rms_error},
          {"uncompensated_max_error", metrics.uncompensated_max_error},
          {"command_peak", peaks_to_json(metrics.command_peak)},
          {"uncompensated_command_peak", peaks_to_json(metrics.uncompensated_command_peak)}};
}

/// The sample series an axis writes, in C3 order.
struct Series {
  const char* key;
  const Eigen::VectorXd* values;
};
std::vector<Series> axis_series(const AxisResult& axis, const ResultJsonOptions& options) {
  std::vector<Series> series{{"command", &axis.command},
                             {"predicted_output", &axis.predicted_output},
                             {"control_points", &axis.control_points}};
  if (options.include_desired) series.push_back({"desired", &axis.desired});
  if (options.include_uncompensated_output)
    series.push_back({"uncompensated_output", &axis.uncompensated_output});
  return series;
}

/// The axis object; `with_series` false leaves the sample series out (written as text).
json axis_to_json(const AxisResult& axis, const ResultJsonOptions& options,
                  bool with_series = true) {
  json zeros = json::array();
  for (const auto& zero : axis.non_minimum_phase_zeros) zeros.push_back({zero.real(), zero.imag()});
  json object = {{"name", axis.name},
                 {"metrics", metrics_to_json(axis.metrics)},
                 {"non_minimum_phase_zeros", std::move(zeros)}};
  if (!axis.baselines.empty()) {
    json baselines = json::object();
    for (const auto& [name, metrics] : axis.baselines) {
      baselines[name] = {{"rms_error", metrics.rms_error},
                         {"max_error", metrics.max_error},
                         {"command_peak", peaks_to_json(metrics.command_peak)}};
    }
    object["baselines"] = std::move(baselines);
  }
  if (axis.learning) object["learning"] = learning_report_to_json(*axis.learning);
  if (with_series)
    for (const Series& s : axis_series(axis, options)) object[s.key] = series_to_json(*s.values);
  return object;
}

/// ,"key":[v0,v1,...] with the shortest text that parses back to each value (as nlohmann
/// writes it); non-finite values become null, also as nlohmann does.
void append_series(std::string& out, const Series& series) {
  out += ",\"";
  out += series.key;
  out += "\":[";
  // Written in place (a value is at most 24 characters and its comma; write_shortest wants
  // kShortestDoubleChars of room), then cut to length: no capacity check per value.
  const Eigen::VectorXd& v = *series.values;
  const std::size_t start = out.size();
  out.resize(start + 25 * static_cast<std::size_t>(v.size()) + kShortestDoubleChars);
  char* p = out.data() + start;
  for (Eigen::Index k = 0; k < v.size(); ++k) {
    if (k) *p++ = ',';
    if (!std::isfinite(v(k))) {
      std::memcpy(p, "null", 4);
      p += 4;
      continue;
    }
    p = write_shortest(p, v(k));
  }
  out.resize(static_cast<std::size_t>(p - out.data()));
  out += ']';
}

json contour_to_json(const ContourMetrics& contour) {
  return {{"rms_error", contour.rms_error},
          {"max_error", contour.max_error},
          {"uncompensated_rms_error", contour.uncompensated_rms_error},
          {"uncompensated_max_error", contour.uncompensated_max_error}};
}

json solver_to_json(const SolverSummary& solver) {
  json object = {{"status", enum_to_string(solver.status)},
                 {"iterations", solver.iterations},
                 {"solve_ms", solver.solve_ms},
                 {"condition_estimate", solver.condition_estimate}};
  if (!solver.message.empty()) object["message"] = solver.message;
  return object;
}

/// C3 "spline_search": what a spline search chose and every candidate on the way (claim 8).
json spline_search_to_json(const SplineSearchReport& report) {
  json trajectory = json::array();
  for (const SplineSearchStep& step : report.trajectory) {
    json item = {{"control_points", step.control_points},
                 {"rms_error", step.rms_error ? json(*step.rms_error) : json(nullptr)},
                 {"status", step.status}};
    if (report.mode == "adaptive_knots") item["inserted_knots"] = step.inserted_knots;
    trajectory.push_back(std::move(item));
  }
  return {{"mode", report.mode},
          {"metric", "worst_axis_rms_error"},
          {"target_rms", report.target_rms ? json(*report.target_rms) : json(nullptr)},
          {"target_met", report.target_met},
          {"min_control_points", report.min_control_points},
          {"max_control_points", report.max_control_points},
          {"control_points", report.chosen_control_points},
          {"knots", report.knots},
          {"trajectory", std::move(trajectory)}};
}

/// Everything but "axes".
json result_without_axes(const CompensationResult& result, const std::string& job_id) {
  const JobStatus status = result.succeeded() ? JobStatus::kSucceeded : JobStatus::kFailed;
  json object = {{"job_id", job_id},
                 {"status", enum_to_string(status)},
                 {"sample_time_s", result.sample_time_s}};
  if (result.contour) object["contour"] = contour_to_json(*result.contour);
  if (!result.coupled.empty()) object["coupled"] = detail::coupled_to_json(result.coupled);
  object["solver"] = solver_to_json(result.solver);
  if (result.spline_search) object["spline_search"] = spline_search_to_json(*result.spline_search);
  if (status == JobStatus::kFailed) {
    // Same shape as the REST error objects of C5; the code is the solver status.
    object["error"] = {
        {"code", enum_to_string(result.solver.status)},
        {"message", result.solver.message.empty()
                        ? "solver status " + std::string(enum_to_string(result.solver.status))
                        : result.solver.message}};
  }
  return object;
}

}  // namespace

json result_to_json(const CompensationResult& result, const std::string& job_id,
                    const ResultJsonOptions& options) {
  json object = result_without_axes(result, job_id);
  json axes = json::array();
  for (const AxisResult& axis : result.axes) axes.push_back(axis_to_json(axis, options));
  object["axes"] = std::move(axes);
  return object;
}

std::string result_to_json_text(const CompensationResult& result, const std::string& job_id,
                                const ResultJsonOptions& options) {
  std::size_t values = 0;
  for (const AxisResult& axis : result.axes)
    for (const Series& s : axis_series(axis, options))
      values += static_cast<std::size_t>(s.values->size());
  std::string out;
  out.reserve(25 * values + 4096);
  out += "{\"axes\":[";
  for (std::size_t a = 0; a < result.axes.size(); ++a) {
    if (a) out += ',';
    const std::string small = axis_to_json(result.axes[a], options, false).dump();
    out.append(small, 0, small.size() - 1);  // an object with "name": drop its closing brace
    for (const Series& s : axis_series(result.axes[a], options)) append_series(out, s);
    out += '}';
  }
  out += "],";
  const std::string rest = result_without_axes(result, job_id).dump();
  out.append(rest, 1, std::string::npos);  // a non-empty object: its members and closing brace
  return out;
}

}  // namespace quell::codec
