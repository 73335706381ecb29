// C2 "learn_from": the next iteration of a learning loop. The job inherits everything from
// its source job (fields given override it, except the basis: spline, samples and sample time
// must stay, since p_k lives in the source's basis), takes the refined plant of the source's
// measurement, and gets a LearningStep per axis from the measured tracking error.
#include <cmath>

#include "quell/codec/measurement_codec.hpp"
#include "quell/codec/toolpath_codec.hpp"
#include "quell/error.hpp"
#include "quell/service/job_record.hpp"
#include "routes.hpp"

namespace quell::service::routes {
namespace {

using nlohmann::json;

HttpResponse refuse(const std::string& field, const std::string& message) {
  return error_response(400, "invalid_field", field, message);
}

// The source's job with the request's fields laid over it; a refusal through `error`.
// `plant_given[a]`: the request set axis a's plant itself (no refined model then).
std::optional<json> overlay(const json& source, const json& body, std::vector<bool>& plant_given,
                            HttpResponse& error) {
  json job = source;
  plant_given.assign(job["axes"].size(), false);
  for (const auto& [key, value] : body.items()) {
    if (key == "learn_from" || value.is_null()) continue;
    if (key == "sample_time_s") {
      const double given = value.is_number() ? value.get<double>() : -1;
      const double expected = source.at("sample_time_s").get<double>();
      if (!(std::abs(given - expected) <= 1e-9 * expected)) {
        error = refuse(key, "must equal the source job's " + json(expected).dump() +
                                " s (the learning step lives in its samples)");
        return std::nullopt;
      }
    } else if (key == "spline" || key == "settle_s") {
      if (value != source.value(key, json())) {
        error = refuse(key, "must equal the source job's (" + source.value(key, json()).dump() +
                                "): the previous control points live in its basis");
        return std::nullopt;
      }
    } else if (key == "axes") {
      if (!value.is_array() || value.size() != job["axes"].size()) {
        error = refuse("axes", "must list the source job's " + std::to_string(job["axes"].size()) +
                                   " axes, in its order");
        return std::nullopt;
      }
      for (std::size_t a = 0; a < value.size(); ++a) {
        const std::string field = indexed("axes", a);
        json& axis = job["axes"][a];
        const json& given = value[a];
        if (!given.is_object() || given.value("name", json()) != axis["name"]) {
          error = refuse(field + ".name", "must be the source job's axis " + axis["name"].dump());
          return std::nullopt;
        }
        if (given.contains("desired") &&
            (!given["desired"].is_array() || given["desired"].size() != axis["desired"].size())) {
          error =
              refuse(field + ".desired", "must have the source job's " +
                                             std::to_string(axis["desired"].size()) + " samples");
          return std::nullopt;
        }
        if (given.contains("plant") || given.contains("plant_id")) {
          for (const char* plant_key : {"plant", "plant_id", "plant_version"})
            axis.erase(plant_key);
          plant_given[a] = true;
        }
        for (const auto& [axis_key, axis_value] : given.items()) axis[axis_key] = axis_value;
      }
    } else {
      job[key] = value;
    }
  }
  if (job.contains("lookahead") && job["lookahead"].value("mode", json("full")) != "full") {
    error = refuse("lookahead.mode", "learn_from needs full look-ahead (mode \"full\")");
    return std::nullopt;
  }
  return job;
}

}  // namespace

HttpResponse submit_learning_job(const Context& context, const json& body) {
  codec::LearnFromSpec spec;
  try {
    spec = codec::learn_from_from_json(body.at("learn_from"));
  } catch (const InvalidInput& error) {
    return invalid("invalid_field", error.at("learn_from"));
  }
  HttpResponse error;
  const auto source = find_executed_job(context, spec.job_id, "learn_from.job_id", error);
  if (!source) return error;
  if (spec.measurement) {
    const auto owner = context.measurements.job_of(*spec.measurement);
    if (!owner) {
      return refuse("learn_from.measurement", "no measurement '" + *spec.measurement + "'");
    }
    if (*owner != spec.job_id) {
      return refuse("learn_from.measurement", "measurement '" + *spec.measurement +
                                                  "' belongs to job '" + *owner + "', not to '" +
                                                  spec.job_id + "'");
    }
  } else {
    const auto newest = context.measurements.newest(spec.job_id);
    if (!newest) {
      return refuse(
          "learn_from.measurement",
          "job '" + spec.job_id + "' has no measurement yet (POST /api/v1/jobs/{id}/measurements)");
    }
    spec.measurement = newest->at("id").get<std::string>();
  }
  const auto measurement = context.measurements.load(spec.job_id, *spec.measurement);
  const auto record = context.jobs.record(spec.job_id);
  if (!measurement || !record) {
    return refuse("learn_from.measurement",
                  "measurement '" + *spec.measurement + "' is no longer readable");
  }
  if (codec::is_toolpath_job(record->at("job"))) {  // its axes are planned, not listed
    return refuse("learn_from.job_id", "job '" + spec.job_id +
                                           "' is a toolpath job: learning from one is not "
                                           "supported yet");
  }
  std::vector<bool> plant_given;
  auto job = overlay(record->at("job"), body, plant_given, error);
  if (!job) return error;

  const json source_view = context.jobs.view(spec.job_id).value_or(json::object());
  json annotations = {{"series_id", source_view.value("series_id", spec.job_id)},
                      {"iteration", source_view.value("iteration", 0) + 1},
                      {"learn_from", codec::learn_from_to_json(spec)},
                      {"axes", json::array()}};
  json learning = json::array();
  try {
    for (std::size_t a = 0; a < source->axes.size(); ++a) {
      const AxisLearning axis_learning = learning_for_axis(*measurement, a, *source, spec);
      learning.push_back(learning_step_to_json(axis_learning.step));
      json axis_annotation = {
          {"learning", {{"source_job", spec.job_id}, {"measurement", *spec.measurement}}}};
      if (!axis_learning.message.empty()) {
        axis_annotation["learning"]["message"] = axis_learning.message;
      }
      // The refined plant of the measurement, as the version it was stored as (if any).
      const json update = measurement->at("axes")[a].value("model_update", json::object());
      if (spec.update_model && !plant_given[a] && update.value("status", "") == "refined") {
        json& axis = (*job)["axes"][a];
        for (const char* plant_key : {"plant", "plant_id", "plant_version"}) axis.erase(plant_key);
        axis["plant"] = {{"model", update.at("model")}};
        if (update.contains("version")) {
          axis_annotation["plant"] = {{"id", update.at("plant_id")},
                                      {"version", update.at("version")}};
        }
      }
      annotations["axes"].push_back(std::move(axis_annotation));
    }
  } catch (const InvalidInput& invalid_step) {
    return invalid("invalid_field", invalid_step);
  }
  return queue_job(context, *job,
                   {.learning = std::move(learning),
                    .annotations = std::move(annotations),
                    .plant_copies = record->value("plant_versions", json::object())});
}

}  // namespace quell::service::routes
