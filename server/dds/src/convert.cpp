#include "quell/dds/convert.hpp"

#include <limits>

#include "quell/codec/json_codec.hpp"
#include "quell/error.hpp"

namespace quell::dds {

using nlohmann::json;

namespace {

json parse_options(const std::string& text, const std::string& field) {
  if (text.empty()) return json::object();
  json options;
  try {
    options = codec::parse_json(text);
  } catch (const InvalidInput& error) {
    throw error.at(field);
  }
  if (!options.is_object()) throw InvalidInput(field, "must be a JSON object");
  return options;
}

std::string indexed(const std::string& name, std::size_t index) {
  return name + "[" + std::to_string(index) + "]";
}

json samples_to_json(const std::vector<double>& samples) {
  // nlohmann keeps NaN and infinity as numbers, so the C2 validator reports them by index.
  json array = json::array();
  array.get_ref<json::array_t&>().assign(samples.begin(), samples.end());
  return array;
}

// null is how C3 writes a non-finite value; anything else that is not a number is refused
// rather than sent as 0 (a typo in a controller's job file must not move an axis).
std::vector<double> samples_from_json(const json& array, const std::string& field) {
  if (!array.is_array()) throw InvalidInput(field, "must be an array of numbers");
  std::vector<double> samples;
  samples.reserve(array.size());
  for (std::size_t k = 0; k < array.size(); ++k) {
    const json& value = array[k];
    if (value.is_number()) {
      samples.push_back(value.get<double>());
    } else if (value.is_null()) {
      samples.push_back(std::numeric_limits<double>::quiet_NaN());
    } else {
      throw InvalidInput(indexed(field, k), "must be a number");
    }
  }
  return samples;
}

CommandPeak peak_from_json(const json& peak) {
  CommandPeak result;
  result.velocity(peak.value("velocity", 0.0));
  result.acceleration(peak.value("acceleration", 0.0));
  result.jerk(peak.value("jerk", 0.0));
  return result;
}

json peak_to_json(const CommandPeak& peak) {
  return {
      {"velocity", peak.velocity()}, {"acceleration", peak.acceleration()}, {"jerk", peak.jerk()}};
}

}  // namespace

json plant_to_c1(const PlantModel& plant, const std::string& field) {
  json c1 = json::object();
  if (!plant.name().empty()) c1["name"] = plant.name();
  if (!plant.modes().empty()) {
    if (!plant.model_json().empty()) {
      throw InvalidInput(field + ".model_json", "give either modes or model_json, not both");
    }
    json modes = json::array();
    for (const ModalMode& mode : plant.modes()) {
      modes.push_back({{"frequency_hz", mode.frequency_hz()},
                       {"damping_ratio", mode.damping_ratio()},
                       {"alpha", mode.alpha()},
                       {"beta", mode.beta()}});
    }
    c1["model"] = {{"type", "modal"}, {"modes", std::move(modes)}};
    return c1;
  }
  if (plant.model_json().empty()) {
    throw InvalidInput(field + ".modes", "a plant needs modes or a C1 model in model_json");
  }
  c1["model"] = parse_options(plant.model_json(), field + ".model_json");
  return c1;
}

PlantModel plant_from_c1(const json& plant, const std::string& plant_id) {
  PlantModel result;
  result.plant_id(plant_id);
  result.name(plant.value("name", ""));
  const json& model = plant.at("model");
  if (model.value("type", "") == "modal") {
    for (const json& mode : model.at("modes")) {
      ModalMode m;
      m.frequency_hz(mode.at("frequency_hz").get<double>());
      m.damping_ratio(mode.at("damping_ratio").get<double>());
      m.alpha(mode.value("alpha", 0.0));
      m.beta(mode.value("beta", 0.0));
      result.modes().push_back(m);
    }
  } else {
    result.model_json(model.dump());
  }
  return result;
}

json request_to_c2(const CompensationRequest& request) {
  json job = parse_options(request.options_json(), "options_json");
  for (const char* typed : {"sample_time_s", "axes"}) {
    if (job.contains(typed)) {
      throw InvalidInput(std::string("options_json.") + typed,
                         "is a typed field of CompensationRequest; leave it out of options_json");
    }
  }
  job["sample_time_s"] = request.sample_time_s();
  json axes = json::array();
  for (std::size_t a = 0; a < request.axes().size(); ++a) {
    const RequestAxis& axis = request.axes()[a];
    json c2 = {{"desired", samples_to_json(axis.desired())}};
    if (!axis.name().empty()) c2["name"] = axis.name();
    const std::string field = indexed("axes", a);
    if (!axis.plant_id().empty() && !axis.plant().empty()) {
      throw InvalidInput(field + ".plant", "give either plant_id or an inline plant, not both");
    }
    if (!axis.plant_id().empty()) {
      c2["plant_id"] = axis.plant_id();
    } else if (!axis.plant().empty()) {
      c2["plant"] = plant_to_c1(axis.plant().front(), field + ".plant[0]");
    }
    axes.push_back(std::move(c2));
  }
  job["axes"] = std::move(axes);
  return job;
}

CompensationRequest request_from_c2(const json& job, const std::string& request_id) {
  CompensationRequest request;
  request.request_id(request_id);
  request.sample_time_s(job.at("sample_time_s").get<double>());
  json options = job;
  options.erase("sample_time_s");
  options.erase("axes");
  if (!options.empty()) request.options_json(options.dump());
  for (const json& axis : job.at("axes")) {
    RequestAxis typed;
    typed.name(axis.value("name", ""));
    typed.desired(samples_from_json(axis.at("desired"),
                                    "axes[" + std::to_string(request.axes().size()) + "].desired"));
    if (axis.contains("plant_id")) typed.plant_id(axis.at("plant_id").get<std::string>());
    if (axis.contains("plant")) typed.plant().push_back(plant_from_c1(axis.at("plant"), ""));
    request.axes().push_back(std::move(typed));
  }
  return request;
}

CompensationResult result_from_c3(const json& c3, const std::string& request_id) {
  CompensationResult result;
  result.request_id(request_id);
  result.job_id(c3.value("job_id", ""));
  result.status(c3.value("status", ""));
  result.sample_time_s(c3.value("sample_time_s", 0.0));
  for (const json& axis : c3.value("axes", json::array())) {
    AxisResult typed;
    typed.name(axis.value("name", ""));
    typed.command(samples_from_json(axis.value("command", json::array()), "axes[].command"));
    typed.predicted_output(samples_from_json(axis.value("predicted_output", json::array()),
                                             "axes[].predicted_output"));
    typed.control_points(
        samples_from_json(axis.value("control_points", json::array()), "axes[].control_points"));
    const json metrics = axis.value("metrics", json::object());
    AxisMetrics m;
    m.rms_error(metrics.value("rms_error", 0.0));
    m.max_error(metrics.value("max_error", 0.0));
    m.uncompensated_rms_error(metrics.value("uncompensated_rms_error", 0.0));
    m.uncompensated_max_error(metrics.value("uncompensated_max_error", 0.0));
    m.command_peak(peak_from_json(metrics.value("command_peak", json::object())));
    typed.metrics(m);
    // A named copy: items() of the temporary value() returns would refer to it after it
    // is destroyed (stack-use-after-scope under ASan).
    const json baselines = axis.value("baselines", json::object());
    for (const auto& [name, baseline] : baselines.items()) {
      BaselineMetrics b;
      b.name(name);
      b.rms_error(baseline.value("rms_error", 0.0));
      b.max_error(baseline.value("max_error", 0.0));
      b.command_peak(peak_from_json(baseline.value("command_peak", json::object())));
      typed.baselines().push_back(std::move(b));
    }
    result.axes().push_back(std::move(typed));
  }
  if (c3.contains("contour")) {
    const json& contour = c3.at("contour");
    result.has_contour(true);
    result.contour().rms_error(contour.value("rms_error", 0.0));
    result.contour().max_error(contour.value("max_error", 0.0));
    result.contour().uncompensated_rms_error(contour.value("uncompensated_rms_error", 0.0));
    result.contour().uncompensated_max_error(contour.value("uncompensated_max_error", 0.0));
  }
  const json solver = c3.value("solver", json::object());
  result.solver().status(solver.value("status", ""));
  result.solver().iterations(solver.value("iterations", 0));
  result.solver().solve_ms(solver.value("solve_ms", 0.0));
  result.solver().message(solver.value("message", ""));
  if (c3.contains("error")) {
    result.error_code(c3.at("error").value("code", ""));
    result.error_message(c3.at("error").value("message", ""));
  }
  return result;
}

json result_to_c3(const CompensationResult& result) {
  json axes = json::array();
  for (const AxisResult& axis : result.axes()) {
    const AxisMetrics& m = axis.metrics();
    json c3 = {{"name", axis.name()},
               {"command", samples_to_json(axis.command())},
               {"predicted_output", samples_to_json(axis.predicted_output())},
               {"control_points", samples_to_json(axis.control_points())},
               {"metrics",
                {{"rms_error", m.rms_error()},
                 {"max_error", m.max_error()},
                 {"uncompensated_rms_error", m.uncompensated_rms_error()},
                 {"uncompensated_max_error", m.uncompensated_max_error()},
                 {"command_peak", peak_to_json(m.command_peak())}}}};
    if (!axis.baselines().empty()) {
      json baselines = json::object();
      for (const BaselineMetrics& b : axis.baselines()) {
        baselines[b.name()] = {{"rms_error", b.rms_error()},
                               {"max_error", b.max_error()},
                               {"command_peak", peak_to_json(b.command_peak())}};
      }
      c3["baselines"] = std::move(baselines);
    }
    axes.push_back(std::move(c3));
  }
  json c3 = {{"job_id", result.job_id()},
             {"status", result.status()},
             {"sample_time_s", result.sample_time_s()},
             {"axes", std::move(axes)}};
  if (result.has_contour()) {
    const ContourMetrics& c = result.contour();
    c3["contour"] = {{"rms_error", c.rms_error()},
                     {"max_error", c.max_error()},
                     {"uncompensated_rms_error", c.uncompensated_rms_error()},
                     {"uncompensated_max_error", c.uncompensated_max_error()}};
  }
  c3["solver"] = {{"status", result.solver().status()},
                  {"iterations", result.solver().iterations()},
                  {"solve_ms", result.solver().solve_ms()}};
  if (!result.solver().message().empty()) c3["solver"]["message"] = result.solver().message();
  if (!result.error_code().empty() || !result.error_message().empty()) {
    c3["error"] = {{"code", result.error_code()}, {"message", result.error_message()}};
    if (!result.error_field().empty()) c3["error"]["field"] = result.error_field();
  }
  return c3;
}

}  // namespace quell::dds
