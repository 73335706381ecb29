// /api/v1/jobs/{id}/measurements: C7 measurements of executed jobs (JSON or CSV), the model
// refinement they drive (new plant versions), and their plot overlay. The fit runs on the
// handler thread, like the FRF fit of POST /plants: the client waits for the 201 with the
// refined model anyway, and the size is bounded by the job's own budget (a measurement is
// exactly as long as the job's command).
#include "quell/codec/measurement_codec.hpp"
#include "quell/error.hpp"
#include "quell/service/clock.hpp"
#include "routes.hpp"

namespace quell::service::routes {

using nlohmann::json;

std::optional<ExecutedJob> find_executed_job(const Context& context, const std::string& job_id,
                                             const std::string& field, HttpResponse& error) {
  const auto status = context.jobs.status(job_id);
  if (!status || !context.caller.sees(context.jobs.owner(job_id).value_or(""))) {
    error = field.empty()
                ? not_found("job", job_id)
                : error_response(400, "invalid_field", field, "no job with id '" + job_id + "'");
    return std::nullopt;
  }
  const auto record =
      *status == codec::JobStatus::kSucceeded ? context.jobs.record(job_id) : std::nullopt;
  const auto result = record ? context.jobs.result(job_id) : nullptr;
  if (!result) {
    error = error_response(409, "not_succeeded", field,
                           "job '" + job_id + "' has status " +
                               std::string(codec::enum_to_string(*status)) +
                               "; only a succeeded job was executed");
    return std::nullopt;
  }
  return executed_job(job_id, *record, *result);
}

HttpResponse post_measurement(const Context& context, const std::string& job_id,
                              const HttpRequest& request, const Target& target) {
  HttpResponse error;
  auto job = find_executed_job(context, job_id, "", error);
  if (!job) return error;
  codec::MeasurementInput input;
  try {
    if (is_csv_media_type(request.header("content-type"))) {
      input = codec::measurement_from_csv(request.body, target.query);
    } else {
      const auto body = parse_body(request, error);
      if (!body) return error;
      input = codec::measurement_from_json(*body);
    }
  } catch (const std::exception& invalid_measurement) {
    return invalid("invalid_field", invalid_measurement);
  }
  MeasurementAnalysis analysis;
  try {
    const auto order = match_measurement(input, *job, context.config.limits);
    analysis = analyze_measurement(input, order, *job);
  } catch (const InvalidInput& invalid_measurement) {
    return invalid("invalid_field", invalid_measurement);
  }

  const std::string id = new_id();
  const std::int64_t created_ms = now_unix_ms();
  json record = std::move(analysis.record);
  // Plant versions first: the record never names a version that is not on disk.
  for (const RefinedPlant& refined : analysis.improved) {
    const ExecutedJob::Axis& axis = job->axes[refined.axis];
    json& update = record["axes"][refined.axis]["model_update"];
    if (!axis.plant_id) continue;
    update["plant_id"] = *axis.plant_id;
    update["from_version"] = axis.plant_version;
    const json fit_summary = {{"prediction_error_before", update["prediction_error_before"]},
                              {"prediction_error_after", update["prediction_error_after"]},
                              {"iterations", update["iterations"]},
                              {"converged", update["converged"]},
                              {"samples_used", update["samples_used"]}};
    const auto version = context.plants.add_version(
        *axis.plant_id, refined.model,
        {.job_id = job_id, .measurement_id = id, .from_version = axis.plant_version}, fit_summary);
    if (version) {
      update["version"] = *version;
    } else {
      update["message"] = "plant '" + *axis.plant_id + "' was deleted: no version stored";
    }
  }
  // A kept model names the plant it was checked against, without a new version.
  for (std::size_t a = 0; a < job->axes.size(); ++a) {
    json& update = record["axes"][a]["model_update"];
    if (job->axes[a].plant_id && update.value("status", "") == "kept") {
      update["plant_id"] = *job->axes[a].plant_id;
      update["from_version"] = job->axes[a].plant_version;
    }
  }
  json stored = {{"id", id},
                 {"job_id", job_id},
                 {"created_at", iso8601_utc(created_ms)},
                 {"created_ms", created_ms}};
  for (auto& [key, value] : record.items()) stored[key] = std::move(value);
  context.measurements.add(stored);  // durable before the 201
  HttpResponse response = json_response(201, MeasurementRegistry::summary_of(stored));
  response.headers.emplace_back("Location", "/api/v1/jobs/" + job_id + "/measurements/" + id);
  return response;
}

HttpResponse list_measurements(const Context& context, const std::string& job_id) {
  if (!context.jobs.status(job_id)) return not_found("job", job_id);
  json measurements = json::array();
  for (json& summary : context.measurements.list(job_id))
    measurements.push_back(std::move(summary));
  return json_response(200, {{"measurements", std::move(measurements)}});
}

HttpResponse get_measurement(const Context& context, const std::string& job_id,
                             const std::string& measurement_id) {
  if (!context.jobs.status(job_id)) return not_found("job", job_id);
  auto record = context.measurements.load(job_id, measurement_id);
  if (!record) return not_found("measurement of job '" + job_id + "'", measurement_id);
  record->erase("created_ms");
  // The executed command of every axis, also where it was the job's own.
  if (const auto result = context.jobs.result(job_id)) {
    for (std::size_t a = 0; a < (*record)["axes"].size() && a < result->at("axes").size(); ++a) {
      json& axis = (*record)["axes"][a];
      if (!axis.contains("command")) axis["command"] = result->at("axes")[a].at("command");
    }
  }
  return json_response(200, *record);
}

HttpResponse get_measurement_plot(const Context& context, const std::string& job_id,
                                  const std::string& measurement_id, const Target& target) {
  HttpResponse error;
  const std::optional<std::size_t> points = plot_max_points(context, target, error);
  if (!points) return error;
  const std::size_t max_points = *points;
  const auto job = find_executed_job(context, job_id, "", error);
  if (!job) return error;
  const auto record = context.measurements.load(job_id, measurement_id);
  if (!record) return not_found("measurement of job '" + job_id + "'", measurement_id);
  json body = measurement_plot(*record, *job, max_points);
  body["job_id"] = job_id;
  body["measurement_id"] = measurement_id;
  return json_response(200, body);
}

}  // namespace quell::service::routes
