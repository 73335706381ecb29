#include "quell/service/job_record.hpp"

#include <string>
#include <vector>

#include "quell/codec/json_codec.hpp"
#include "quell/codec/mimo_codec.hpp"
#include "quell/error.hpp"

namespace quell::service {
namespace {

using nlohmann::json;

Eigen::VectorXd vector_from_json(const json& values) {
  const auto samples = values.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(samples.data(),
                                           static_cast<Eigen::Index>(samples.size()));
}

json vector_to_json(const Eigen::VectorXd& values) {
  return json(std::vector<double>(values.data(), values.data() + values.size()));
}

}  // namespace

json learning_step_to_json(const LearningStep& step) {
  json object = {{"previous_control_points", vector_to_json(step.previous_control_points)},
                 {"tracking_error", vector_to_json(step.tracking_error)},
                 {"noise_rms", step.noise_rms}};
  if (step.gain) object["gain"] = *step.gain;
  if (step.regularization) object["regularization"] = *step.regularization;
  return object;
}

LearningStep learning_step_from_json(const json& object) {
  LearningStep step;
  step.previous_control_points = vector_from_json(object.at("previous_control_points"));
  step.tracking_error = vector_from_json(object.at("tracking_error"));
  step.noise_rms = object.value("noise_rms", 0.0);
  if (object.contains("gain")) step.gain = object.at("gain").get<double>();
  if (object.contains("regularization")) {
    step.regularization = object.at("regularization").get<double>();
  }
  return step;
}

namespace {

// The copies the record keeps: a deleted or refined plant never changes a queued job.
codec::VersionedPlantResolver record_resolver(const json& record) {
  static const json kNone = json::object();
  const json& plants = record.contains("plants") ? record.at("plants") : kNone;
  const json& versions = record.contains("plant_versions") ? record.at("plant_versions") : kNone;
  return [&plants, &versions](const codec::PlantReference& reference) -> std::optional<PlantModel> {
    if (reference.version) {
      const std::string version = std::to_string(*reference.version);
      if (versions.contains(reference.id) && versions.at(reference.id).contains(version)) {
        return codec::plant_from_json(versions.at(reference.id).at(version)).model;
      }
    }
    if (!plants.contains(reference.id)) return std::nullopt;
    return codec::plant_from_json(plants.at(reference.id)).model;
  };
}

// The record's copies of the MIMO plants of coupled[].plant_id.
codec::MimoPlantResolver record_mimo_resolver(const json& record) {
  static const json kNone = json::object();
  const json& versions = record.contains("plant_versions") ? record.at("plant_versions") : kNone;
  return [&versions](const codec::PlantReference& reference) -> std::optional<MimoPlantModel> {
    const std::string version = std::to_string(reference.version.value_or(1));
    if (!versions.contains(reference.id) || !versions.at(reference.id).contains(version))
      return std::nullopt;
    return codec::mimo_plant_from_json(versions.at(reference.id).at(version)).mimo;
  };
}

}  // namespace

std::shared_ptr<const codec::ToolpathJob> toolpath_from_record(const json& record) {
  if (!codec::is_toolpath_job(record.at("job"))) return nullptr;
  return std::make_shared<const codec::ToolpathJob>(
      codec::read_toolpath_job(record.at("job"), record_resolver(record)));
}

CompensationJob job_from_record(const json& record) {
  CompensationJob job =
      codec::job_from_json(record.at("job"), record_resolver(record), record_mimo_resolver(record));
  if (record.contains("learning")) {
    const json& steps = record.at("learning");
    for (std::size_t a = 0; a < job.axes.size() && a < steps.size(); ++a) {
      if (!steps[a].is_null()) job.axes[a].learning = learning_step_from_json(steps[a]);
    }
    quell::validate(job);
  }
  return job;
}

void annotate_view(json& view, const json& annotations) {
  if (!annotations.is_object()) return;
  for (const char* key : {"series_id", "iteration", "learn_from"}) {
    if (annotations.contains(key)) view[key] = annotations.at(key);
  }
  if (!annotations.contains("axes") || !view.contains("axes")) return;
  const json& axes = annotations.at("axes");
  for (std::size_t a = 0; a < axes.size() && a < view["axes"].size(); ++a) {
    if (axes[a].contains("plant")) view["axes"][a]["plant"] = axes[a].at("plant");
  }
}

void annotate_result(json& result, const json& annotations) {
  if (!annotations.is_object()) return;
  for (const char* key : {"series_id", "learn_from"}) {
    if (annotations.contains(key)) result[key] = annotations.at(key);
  }
  if (!annotations.contains("axes") || !result.contains("axes")) return;
  const json& axes = annotations.at("axes");
  for (std::size_t a = 0; a < axes.size() && a < result["axes"].size(); ++a) {
    json& axis = result["axes"][a];
    if (axes[a].contains("plant")) axis["plant"] = axes[a].at("plant");
    if (axes[a].contains("learning")) {
      if (!axis.contains("learning")) axis["learning"] = json::object();
      for (const auto& [key, value] : axes[a].at("learning").items()) axis["learning"][key] = value;
    }
  }
}

std::string served_result_text(const nlohmann::json& result) {
  const auto dump = [](std::string& out, const nlohmann::json& value) {
    out.append(value.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
  };
  std::string out;
  if (!result.is_object() || !result.contains("axes") || !result["axes"].is_array()) {
    dump(out, result);
    return out;
  }
  // Members in the order dump() writes them (nlohmann::json objects are sorted maps).
  out.push_back('{');
  bool first = true;
  for (const auto& [key, value] : result.items()) {
    if (!first) out.push_back(',');
    first = false;
    dump(out, nlohmann::json(key));
    out.push_back(':');
    if (key != "axes") {
      dump(out, value);
      continue;
    }
    out.push_back('[');
    for (std::size_t a = 0; a < value.size(); ++a) {
      if (a > 0) out.push_back(',');
      const nlohmann::json& axis = value[a];
      if (!axis.is_object()) {
        dump(out, axis);
        continue;
      }
      out.push_back('{');
      bool first_member = true;
      for (const auto& [name, series] : axis.items()) {
        if (name == "desired" || name == "uncompensated_output") continue;
        if (!first_member) out.push_back(',');
        first_member = false;
        dump(out, nlohmann::json(name));
        out.push_back(':');
        dump(out, series);
      }
      out.push_back('}');
    }
    out.push_back(']');
  }
  out.push_back('}');
  return out;
}

}  // namespace quell::service
