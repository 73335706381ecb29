// /api/v1/jobs: C2 jobs in, queued for the worker pool, status and cancellation.
#include <map>

#include "quell/codec/json_codec.hpp"
#include "quell/error.hpp"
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
  // Remember which stored plants the job used: the job record keeps a copy of them.
  std::map<std::string, json> used_plants;
  const codec::PlantResolver resolve = [&](const std::string& id) -> std::optional<PlantModel> {
    const auto entry = context.plants.find(id);
    if (!entry) return std::nullopt;
    used_plants[id] = codec::plant_to_json(entry->record);
    return entry->record.model;
  };
  CompensationJob job;
  try {
    job = codec::job_from_json(body, resolve);
  } catch (const InvalidInput& invalid_job) {
    const bool unknown_plant = invalid_job.problem().starts_with("unknown plant id");
    return invalid(unknown_plant ? "unknown_plant" : "invalid_field", invalid_job);
  } catch (const std::invalid_argument& invalid_job) {
    return invalid("invalid_field", invalid_job);
  }
  const std::size_t max_samples = context.config.limits.max_samples_per_axis;
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const auto samples = static_cast<std::size_t>(job.axes[a].desired.size());
    if (samples > max_samples) {
      return error_response(400, "too_many_samples", indexed("axes", a) + ".desired",
                            "has " + std::to_string(samples) + " samples; this service accepts " +
                                "at most " + std::to_string(max_samples) + " per axis");
    }
  }
  json plants = json::object();
  for (auto& [id, plant] : used_plants) plants[id] = std::move(plant);
  const SubmitOutcome outcome = context.jobs.submit(body, plants, std::move(job));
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
  for (json& view : context.jobs.list(limit)) jobs.push_back(std::move(view));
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
    case CancelOutcome::kAlreadyFinished:
      return error_response(409, "already_finished", "", "job '" + id + "' has already finished");
    case CancelOutcome::kCancelled:
      return json_response(200, *context.jobs.view(id));
    case CancelOutcome::kCancelling:
      break;
  }
  // Running: the cancel takes effect at core's next check (or when the solve returns).
  return json_response(202, *context.jobs.view(id));
}

}  // namespace quell::service::routes
