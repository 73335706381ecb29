// A toolpath job's C3 result -> G-code (result.gcode, quell compensate --gcode).
#include <algorithm>
#include <cctype>

#include "quell/codec/toolpath_codec.hpp"
#include "quell/gcode_writer.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;

Eigen::VectorXd series(const json& values, std::size_t length) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(length));
  const std::size_t given = values.size();
  for (std::size_t k = 0; k < length; ++k) {
    // A carried axis is planned without the settle hold: it holds its last value.
    v(static_cast<Eigen::Index>(k)) = values.at(std::min(k, given - 1)).get<double>();
  }
  return v;
}

std::string number(double value) {
  return json(value).dump();
}

}  // namespace

std::string result_to_gcode(const json& result, const std::string& job_id,
                            double chord_tolerance_mm) {
  if (!result.contains("toolpath"))
    throw InvalidInput("toolpath", "job '" + job_id + "' is not a toolpath job (no G-code)");
  if (!(chord_tolerance_mm > 0 && chord_tolerance_mm <= 10))
    throw InvalidInput("chord_tolerance_mm", "must be a number in (0, 10] mm");
  const json& toolpath = result.at("toolpath");
  const json& axes = result.at("axes");
  if (axes.empty() || !axes.front().contains("command"))
    throw InvalidInput("axes", "job '" + job_id + "' has no command (status " +
                                   result.value("status", std::string("?")) + ")");
  const std::size_t length = axes.front().at("command").size();
  GcodeWriterInput input;
  input.sample_time_s = result.at("sample_time_s").get<double>();
  input.chord_tolerance_mm = chord_tolerance_mm;
  std::string compensated, carried;
  for (const json& axis : toolpath.at("axes")) {
    const std::string name = axis.at("name").get<std::string>();
    GcodeAxisSeries out{.letter = static_cast<char>(std::toupper(name.front()))};
    if (axis.at("compensated").get<bool>()) {
      const auto found = std::find_if(axes.begin(), axes.end(),
                                      [&](const json& a) { return a.at("name") == name; });
      if (found == axes.end()) throw InvalidInput("axes", "no result for axis '" + name + "'");
      out.position = series(found->at("command"), length);
      compensated.push_back(out.letter);
    } else {
      out.position = series(axis.at("planned"), length);
      carried.push_back(out.letter);
    }
    input.axes.push_back(std::move(out));
  }
  for (const json& c : toolpath.at("passthrough")) {
    const std::string text = c.at("text").get<std::string>();
    const std::string line = std::to_string(c.at("line").get<int>());
    // Homing is in the plan as a rapid to machine.home: not homing again mid-program.
    input.passthrough.emplace_back(c.at("sample").get<std::size_t>(),
                                   text.starts_with("G28")
                                       ? "; " + text + " (line " + line + ", planned as a rapid)"
                                       : text + " ; line " + line);
  }
  std::stable_sort(input.passthrough.begin(), input.passthrough.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  const double ts = input.sample_time_s;
  input.header = {
      "Quell: the compensated command of job " + job_id,
      "sample time " + number(ts) + " s, " + std::to_string(length) + " samples (" +
          number(static_cast<double>(length - 1) * ts) + " s), chord tolerance " +
          number(chord_tolerance_mm) + " mm",
      "compensated (FBS command): " + (compensated.empty() ? std::string("none") : compensated) +
          "; carried as planned: " + (carried.empty() ? std::string("none") : carried),
      "ASSUMES the machine's planner runs each G1 at its F from end to end: constant speed, no",
      "acceleration ramps, junction slow-downs or smoothing of its own (set its acceleration,",
      "jerk / junction deviation and input shaping far above these moves' needs, or use a",
      "time-stepped mode). Each move lasts a whole number of samples and F = 60 * length / time,",
      "so the timing is in the F words; the dynamics are already in the positions.",
      "Positions are machine coordinates (the program's G92 offsets applied); commands the",
      "planner carried (M, T, S, G28 ...) come at the sample their program position was reached."};
  return write_gcode(input);
}

}  // namespace quell::codec
