// /api/v1/jobs: C2 jobs in, queued for the worker pool, status and cancellation.
#include <cmath>
#include <map>

#include "quell/codec/json_codec.hpp"
#include "quell/codec/toolpath_codec.hpp"
#include "quell/error.hpp"
#include "quell/service/job_record.hpp"
#include "routes.hpp"

namespace quell::service::routes {

using nlohmann::json;

namespace {

HttpResponse queue_refusal(const SubmitOutcome& outcome) {
  const bool full = outcome.kind == SubmitOutcome::Kind::kQueueFull;
  HttpResponse response =
      error_response(503, full ? "queue_full" : "shutting_down", "",
                     full ? "the job queue is full; retry later"
                          : "the service is shutting down and accepts no new jobs");
  response.headers.emplace_back("Retry-After", std::to_string(outcome.retry_after_s));
  return response;
}

}  // namespace

HttpResponse post_job(const Context& context, const HttpRequest& request) {
  HttpResponse error;
  const auto body = parse_body(request, error);
  if (!body) return error;
  return submit_job(context, *body);
}

HttpResponse submit_job(const Context& context, const json& body) {
  if (body.is_object() && body.contains("learn_from")) return submit_learning_job(context, body);
  return queue_job(context, body, {});
}

HttpResponse queue_job(const Context& context, const json& body, QueuedJobExtras extras) {
  // Remember which stored plants (and versions) the job used: the record keeps copies.
  std::map<std::string, json> used_plants;                   // id -> C1 of the newest version used
  std::map<std::string, std::map<int, json>> used_versions;  // id -> version -> C1
  std::map<std::string, int> newest_seen;  // one "newest" per id for the whole job
  const json no_copies = json::object();
  const json& copies = extras.plant_copies.is_object() ? extras.plant_copies : no_copies;
  const codec::VersionedPlantResolver resolve =
      [&](const codec::PlantReference& reference) -> std::optional<PlantModel> {
    const std::string& id = reference.id;
    // Another tenant's plant is not there for this caller (404, as for GET /plants/{id}).
    if (const auto entry = context.plants.find(id); entry && context.caller.sees(entry->owner)) {
      refuse_mimo_for_axis(*entry);
      const int number = reference.version
                             ? *reference.version
                             : newest_seen.try_emplace(id, entry->newest_version()).first->second;
      const auto version = entry->version(number);
      if (!version) return std::nullopt;
      used_versions[id][number] =
          codec::plant_to_json({.name = entry->record.name, .model = version->model});
      used_plants[id] = used_versions[id].rbegin()->second;  // the newest version used
      return version->model;
    }
    // A source job's copies (learn_from): its plant may have been deleted since.
    const std::string version = std::to_string(reference.version.value_or(0));
    if (reference.version && copies.contains(id) && copies.at(id).contains(version)) {
      used_versions[id][*reference.version] = copies.at(id).at(version);
      used_plants[id] = used_versions[id].rbegin()->second;
      return codec::plant_from_json(copies.at(id).at(version)).model;
    }
    return std::nullopt;
  };
  // coupled[].plant_id: a stored MIMO plant, copied into the record the same way.
  const codec::MimoPlantResolver resolve_mimo =
      [&](const codec::PlantReference& reference) -> std::optional<MimoPlantModel> {
    const std::string& id = reference.id;
    const auto entry = context.plants.find(id);
    if (!entry || !context.caller.sees(entry->owner)) return std::nullopt;
    if (!entry->record.mimo) {
      throw InvalidInput("", "plant '" + id +
                                 "' is a single-axis plant: a coupled group needs a "
                                 "mimo_state_space or mimo_modal plant");
    }
    const int number = reference.version
                           ? *reference.version
                           : newest_seen.try_emplace(id, entry->newest_version()).first->second;
    const auto version = entry->version(number);
    if (!version || !version->mimo) return std::nullopt;
    used_versions[id][number] =
        codec::plant_to_json({.name = entry->record.name, .model = {}, .mimo = version->mimo});
    used_plants[id] = used_versions[id].rbegin()->second;
    return *version->mimo;
  };
  CompensationJob job;
  std::shared_ptr<const codec::ToolpathJob> toolpath;
  const std::size_t max_samples = context.config.limits.max_samples_per_axis;
  try {
    if (codec::is_toolpath_job(body)) {
      auto read = std::make_shared<codec::ToolpathJob>(
          codec::read_toolpath_job(body, resolve, max_samples));
      quell::validate(read->job);
      job = read->job;
      toolpath = std::move(read);
    } else {
      job = codec::job_from_json(body, resolve, resolve_mimo);
    }
  } catch (const TooManySamples& too_long) {
    return error_response(400, "too_many_samples", too_long.field(), too_long.problem());
  } catch (const InvalidInput& invalid_job) {
    const bool unknown_plant = invalid_job.problem().starts_with("unknown plant id");
    return invalid(unknown_plant ? "unknown_plant" : "invalid_field", invalid_job);
  } catch (const std::invalid_argument& invalid_job) {
    return invalid("invalid_field", invalid_job);
  }
  // The budget counts what the solver will hold: the desired samples plus the settle hold
  // (settle_s 9999 on a 201-sample job once expanded to 10^7 samples past the budget).
  const double hold = std::round(job.settle_s / job.sample_time_s);
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const auto samples = static_cast<std::size_t>(job.axes[a].desired.size());
    if (samples > max_samples) {
      return error_response(400, "too_many_samples", indexed("axes", a) + ".desired",
                            "has " + std::to_string(samples) + " samples; this service accepts " +
                                "at most " + std::to_string(max_samples) + " per axis");
    }
    if (static_cast<double>(samples) + hold > static_cast<double>(max_samples)) {
      return error_response(400, "too_many_samples", "settle_s",
                            "a hold of " + std::to_string(job.settle_s) + " s makes axis '" +
                                job.axes[a].name + "' " + std::to_string(samples) + " + " +
                                std::to_string(std::llround(hold)) +
                                " samples; this service accepts at most " +
                                std::to_string(max_samples) + " per axis");
    }
  }
  // Memory, estimated from the expanded job before it is queued (the probe's full look-ahead
  // jobs met the OOM killer; two workers each hold one at its peak).
  if (const MemoryEstimate need = estimate_memory(job);
      need.bytes > static_cast<double>(context.config.limits.max_job_bytes)) {
    const auto megabytes = [](double bytes) { return std::to_string(std::llround(bytes / 1e6)); };
    return error_response(413, "job_too_large", need.field,
                          "this job needs about " + megabytes(need.bytes) +
                              " MB to solve and store; this service accepts at most " +
                              megabytes(static_cast<double>(context.config.limits.max_job_bytes)) +
                              " MB per job");
  }
  json record_extra = json::object();
  if (extras.learning.is_array()) {
    try {
      for (std::size_t a = 0; a < job.axes.size() && a < extras.learning.size(); ++a) {
        if (!extras.learning[a].is_null()) {
          job.axes[a].learning = learning_step_from_json(extras.learning[a]);
        }
      }
      quell::validate(job);
    } catch (const InvalidInput& invalid_step) {
      return invalid("invalid_field", invalid_step);
    }
    record_extra["learning"] = std::move(extras.learning);
  }
  // Pin the version of every stored plant in the stored body, so that a restart re-runs the
  // job on the same models; the annotations say which version each axis used.
  json stored_body = body;
  json annotations = extras.annotations.is_object() ? extras.annotations : json::object();
  if (!annotations.contains("axes")) annotations["axes"] = json::array();
  // A toolpath job's plants are on its machine axes; the annotations follow the job's axes
  // (the machine axes with a plant, in order).
  json& plant_axes = toolpath ? stored_body["machine"]["axes"] : stored_body["axes"];
  std::size_t job_axis = 0;
  for (std::size_t a = 0; a < plant_axes.size(); ++a) {
    json& axis = plant_axes[a];
    if (toolpath && !toolpath->compensated[a]) continue;
    const std::size_t annotated = toolpath ? job_axis++ : a;
    while (annotations["axes"].size() <= annotated) annotations["axes"].push_back(json::object());
    if (!axis.contains("plant_id") || !axis["plant_id"].is_string()) continue;
    const std::string id = axis["plant_id"].get<std::string>();
    const int version =
        axis.contains("plant_version") ? axis["plant_version"].get<int>() : newest_seen.at(id);
    axis["plant_version"] = version;
    annotations["axes"][annotated]["plant"] = {{"id", id}, {"version", version}};
  }
  if (stored_body.contains("coupled") && stored_body["coupled"].is_array()) {
    for (json& group : stored_body["coupled"]) {
      if (!group.contains("plant_id") || !group["plant_id"].is_string()) continue;
      const std::string id = group["plant_id"].get<std::string>();
      if (!group.contains("plant_version")) group["plant_version"] = newest_seen.at(id);
    }
  }
  json plants = json::object();
  for (auto& [id, plant] : used_plants) plants[id] = std::move(plant);
  json versions = json::object();
  for (auto& [id, by_version] : used_versions) {
    for (auto& [number, plant] : by_version)
      versions[id][std::to_string(number)] = std::move(plant);
  }
  record_extra["plant_versions"] = std::move(versions);
  record_extra["annotations"] = std::move(annotations);
  if (!context.caller.tenant.empty()) record_extra["owner"] = context.caller.tenant;
  const SubmitOutcome outcome =
      context.jobs.submit(stored_body, plants, std::move(job), std::move(record_extra), toolpath);
  if (outcome.kind != SubmitOutcome::Kind::kAccepted) return queue_refusal(outcome);
  HttpResponse response = json_response(202, outcome.view);
  response.headers.emplace_back("Location", "/api/v1/jobs/" + outcome.id);
  return response;
}

HttpResponse list_jobs(const Context& context, const Target& target) {
  std::size_t limit = 0;
  try {
    limit = query_size(target, "limit", context.config.limits.default_jobs_listed, 1,
                       context.config.limits.max_jobs_listed);
  } catch (const InvalidInput& error) {
    return invalid("invalid_query", error);
  }
  json jobs = json::array();
  for (json& view : context.jobs.list(limit, context.caller)) jobs.push_back(std::move(view));
  return json_response(200, {{"jobs", std::move(jobs)}});
}

HttpResponse get_job(const Context& context, const std::string& id) {
  auto view = context.jobs.view(id);
  if (!view) return not_found("job", id);
  return json_response(200, *view);
}

HttpResponse delete_job(const Context& context, const std::string& id) {
  switch (context.jobs.cancel(id)) {
    case CancelOutcome::kNotFound:
      return not_found("job", id);
    case CancelOutcome::kAlreadyFinished: {
      // A finished job is deleted: record, result and measurements (204, nothing left).
      if (context.jobs.remove(id) != RemoveOutcome::kRemoved) return not_found("job", id);
      HttpResponse deleted;
      deleted.status = 204;
      deleted.content_type.clear();
      return deleted;
    }
    case CancelOutcome::kCancelled:
      return json_response(200, *context.jobs.view(id));
    case CancelOutcome::kCancelling:
      break;
  }
  // Running: the cancel takes effect at core's next check (or when the solve returns).
  return json_response(202, *context.jobs.view(id));
}

}  // namespace quell::service::routes
