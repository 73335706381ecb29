#include "quell/service/service.hpp"

#include <algorithm>
#include <cctype>
#include <cstring>

#include <unistd.h>

#include "quell/service/log.hpp"
#include "quell/service/target.hpp"
#include "quell/store/atomic_file.hpp"
#include "routes.hpp"

#ifndef QUELL_VERSION
#define QUELL_VERSION "unknown"
#endif

namespace quell::service {
namespace {

/// Seconds a client waits before retrying when the store is unreachable (a database restart).
constexpr int kStoreRetryAfterSeconds = 2;

using nlohmann::json;

bool is_json_media_type(std::optional<std::string_view> content_type) {
  if (!content_type) return false;
  std::string type(content_type->substr(0, content_type->find(';')));
  std::transform(type.begin(), type.end(), type.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  while (!type.empty() && type.back() == ' ') type.pop_back();
  return type == "application/json";
}

HttpResponse method_not_allowed(const std::vector<const char*>& allowed) {
  std::string allow;
  for (const char* method : allowed) {
    allow += (allow.empty() ? "" : ", ") + std::string(method);
    if (std::string_view(method) == "GET") allow += ", HEAD";
  }
  HttpResponse response = error_response(405, "method_not_allowed", "",
                                         "method not allowed here (allowed: " + allow + ")");
  response.headers.emplace_back("Allow", allow);
  return response;
}

/// 507 when the data directory cannot take a write (RFC 4918: the server cannot store what
/// the request needs). Nothing was stored: every store write is atomic.
/// 503 with Retry-After when the store could not be reached at all (a database down): the
/// same request may succeed once it is back.
HttpResponse storage_refusal(const store::StorageError& error, const std::string& target) {
  log_line("error", {{"event", "store_failed"}, {"target", target}, {"message", error.what()}});
  if (error.unreachable()) {
    HttpResponse response = error_response(
        503, "store_unavailable", "",
        "the service cannot reach its store right now; nothing was stored: retry later");
    response.headers.emplace_back("Retry-After", std::to_string(kStoreRetryAfterSeconds));
    response.route = "error";
    return response;
  }
  HttpResponse response = error_response(
      507, "storage_error", "",
      std::string("the service could not store this request (") + error.reason() +
          (error.disk_full() ? "); free space in its data directory and retry" : ")"));
  response.route = "error";
  return response;
}

// hostname-pid: unique among replicas on one database unless two hosts share a name.
std::string default_replica_id() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::strcpy(host, "quell");
  return std::string(host) + "-" + std::to_string(getpid());
}

// One API route: its template (for metrics), and what each method does.
struct Match {
  std::string route;
  std::vector<const char*> methods;  // allowed, for 405
};

}  // namespace

Service::Service(ServiceConfig config, SolveFunction solve)
    : config_([&] {
        if (config.replica_id.empty()) config.replica_id = default_replica_id();
        return std::move(config);
      }()),
      started_(std::chrono::steady_clock::now()),
      store_(store::open_store(config_.store, config_.data_dir, config_.fsync)),
      plants_(*store_),
      measurements_(*store_),
      jobs_(*store_, metrics_,
            {.workers = config_.workers,
             .queue_capacity = config_.queue_capacity,
             .result_cache_entries = config_.limits.result_cache_entries,
             .retention = config_.retention,
             .replica_id = config_.replica_id,
             .lease = config_.lease},
            std::move(solve)),
      static_files_(config_.web_root) {}

std::vector<std::string> Service::start() {
  store::LoadedState state = store_->load();
  plants_.restore(state.plants, state.warnings);
  plants_.restore_versions(state.plant_versions, state.warnings);
  measurements_.restore(state.measurements, state.warnings);
  startup_ = {{"damaged_outcomes", state.damaged_outcomes},
              {"damaged_results", state.damaged_results},
              {"requeued", state.pending.size()}};
  jobs_.restore(state.outcomes, state.pending, state.warnings);
  jobs_.add_remove_listener([this](const std::string& id) { measurements_.remove_job(id); });
  startup_["deleted_by_retention"] = jobs_.enforce_retention();
  startup_["warnings"] = state.warnings.size();
  jobs_.start();
  return std::move(state.warnings);
}

bool Service::is_quick(const HttpRequest& request) {
  if (request.method != "GET") return false;
  const std::string_view path =
      std::string_view(request.target).substr(0, request.target.find('?'));
  return path == "/health" || path == "/metrics" || path == "/api/v1/health" ||
         path == "/api/v1/metrics";
}

void Service::record(const std::string& method, const std::string& target,
                     const std::string& remote, const HttpResponse& response, double seconds) {
  const std::string route = response.route.empty() ? "other" : response.route;
  std::error_code no_size;
  const std::uint64_t bytes = response.file.empty()
                                  ? response.body.size()
                                  : std::filesystem::file_size(response.file, no_size);
  metrics_.record_request(method, route, response.status, seconds);
  json fields = {
      {"event", "request"},  {"method", method},          {"target", target.substr(0, 512)},
      {"route", route},      {"status", response.status}, {"bytes", no_size ? 0 : bytes},
      {"ms", seconds * 1e3}, {"remote", remote}};
  if (!response.error_code.empty()) fields["error"] = response.error_code;
  log_line(response.status >= 500 ? "error" : "info", std::move(fields));
}

HttpResponse Service::handle(const HttpRequest& request) {
  Authorization access;
  try {
    access = authorize(request);
  } catch (const std::exception& error) {
    log_line("error", {{"event", "authorize_failed"}, {"message", error.what()}});
    access.refusal = error_response(500, "internal", "", "internal error");
  }
  if (access.refusal) {
    access.refusal->route = "unauthorized";
    return std::move(*access.refusal);
  }
  return handle_as(request, access.caller);
}

HttpResponse Service::handle_as(const HttpRequest& request, const Caller& caller) {
  try {
    if (request.method == "HEAD") {  // every GET route: its status and headers, no body
      HttpRequest get = request;
      get.method = "GET";
      HttpResponse response = route(get, caller);
      response.head_only = true;
      return response;
    }
    return route(request, caller);
  } catch (const store::StorageError& error) {
    return storage_refusal(error, request.target);
  } catch (const store::DamagedFile& error) {
    HttpResponse response =
        error_response(500, "result_damaged", "",
                       std::string(error.what()) +
                           "; it is not served: the service runs the job again on its next start");
    response.route = "error";
    return response;
  } catch (const std::exception& error) {
    // The details (file paths among them) go to the log, not to the client.
    log_line("error",
             {{"event", "handler_failed"}, {"target", request.target}, {"message", error.what()}});
    HttpResponse response =
        error_response(500, "internal", "", "internal error; the service log has the details");
    response.route = "error";
    return response;
  }
}

HttpResponse Service::submit_job(const nlohmann::json& body) {
  try {
    // DDS has no tenants: its jobs are admin's (DDS Security guards that front).
    const Caller admin;
    const routes::Context context{config_, plants_, jobs_, measurements_, admin};
    return routes::submit_job(context, body);
  } catch (const store::StorageError& error) {
    return storage_refusal(error, "dds request");
  } catch (const std::exception& error) {
    log_line("error", {{"event", "submit_failed"}, {"message", error.what()}});
    return error_response(500, "internal", "", "internal error; the service log has the details");
  }
}

HttpResponse Service::route(const HttpRequest& request, const Caller& caller) {
  const Target target = parse_target(request.target);
  if (!target.valid) {
    HttpResponse response = error_response(400, "invalid_target", "", "malformed request target");
    response.route = "invalid";
    return response;
  }
  const std::vector<std::string>& s = target.segments;
  const std::string& method = request.method;
  const routes::Context context{config_, plants_, jobs_, measurements_, caller};

  auto health = [&] {
    const JobGauges gauges = jobs_.gauges();
    const double uptime =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
    return json_response(200, {{"status", "ok"},
                               {"version", QUELL_VERSION},
                               {"uptime_s", uptime},
                               {"workers", gauges.workers},
                               {"queue_depth", gauges.queue_depth},
                               {"queue_capacity", gauges.queue_capacity},
                               {"progress_reporting", core_reports_progress()},
                               {"store_at_start", startup_},
                               // Which replica answered; the store as this replica last saw it.
                               {"replica", config_.replica_id},
                               {"store",
                                {{"backend", config_.store.empty() ? "files" : "postgresql"},
                                 {"reachable", jobs_.store_reachable()}}}});
  };
  auto metrics = [&] {
    HttpResponse response;
    response.content_type = "text/plain; version=0.0.4; charset=utf-8";
    response.body = metrics_.render(jobs_.gauges());
    response.body +=
        "# HELP quell_store_at_start What the start-up check of --data found.\n"
        "# TYPE quell_store_at_start gauge\n";
    response.body +=
        "# HELP quell_store_bytes Finished jobs' records and results on disk.\n"
        "# TYPE quell_store_bytes gauge\nquell_store_bytes " +
        std::to_string(jobs_.stored_bytes()) + "\n";
    for (const auto& [kind, count] : startup_.items())
      response.body += "quell_store_at_start{kind=\"" + kind + "\"} " + count.dump() + "\n";
    return response;
  };

  // Routes outside /api/v1: liveness and metrics at the conventional places, then the dashboard.
  const bool api = s.size() >= 2 && s[0] == "api" && s[1] == "v1";
  if (!api) {
    if (s.size() == 1 && (s[0] == "health" || s[0] == "metrics")) {
      HttpResponse response =
          method == "GET" ? (s[0] == "health" ? health() : metrics()) : method_not_allowed({"GET"});
      response.route = "/" + s[0];
      return response;
    }
    HttpResponse response =
        s.size() >= 1 && s[0] == "api"
            ? error_response(404, "not_found", "", "no such API route")
            : (method == "GET" ? static_files_.serve(s) : method_not_allowed({"GET"}));
    response.route = s.size() >= 1 && s[0] == "api" ? "unknown" : "static";
    return response;
  }

  const std::vector<std::string> r(s.begin() + 2, s.end());  // after /api/v1
  const std::size_t n = r.size();
  // Each branch names the route template and the methods it allows; unknown paths are 404.
  Match match;
  if (n == 1 && r[0] == "health") {
    match = {"/api/v1/health", {"GET"}};
  } else if (n == 1 && r[0] == "metrics") {
    match = {"/api/v1/metrics", {"GET"}};
  } else if (n == 1 && r[0] == "whoami") {
    match = {"/api/v1/whoami", {"GET"}};
  } else if (n == 1 && r[0] == "plants") {
    match = {"/api/v1/plants", {"GET", "POST"}};
  } else if (n == 2 && r[0] == "plants") {
    match = {"/api/v1/plants/{id}", {"GET", "DELETE"}};
  } else if (n == 3 && r[0] == "plants" && r[2] == "frequency_response") {
    match = {"/api/v1/plants/{id}/frequency_response", {"GET"}};
  } else if (n == 3 && r[0] == "plants" && r[2] == "versions") {
    match = {"/api/v1/plants/{id}/versions", {"GET"}};
  } else if (n == 4 && r[0] == "plants" && r[2] == "versions") {
    match = {"/api/v1/plants/{id}/versions/{version}", {"GET"}};
  } else if (n == 3 && r[0] == "jobs" && r[2] == "measurements") {
    match = {"/api/v1/jobs/{id}/measurements", {"GET", "POST"}};
  } else if (n == 4 && r[0] == "jobs" && r[2] == "measurements") {
    match = {"/api/v1/jobs/{id}/measurements/{mid}", {"GET"}};
  } else if (n == 5 && r[0] == "jobs" && r[2] == "measurements" && r[4] == "plot") {
    match = {"/api/v1/jobs/{id}/measurements/{mid}/plot", {"GET"}};
  } else if (n == 1 && r[0] == "series") {
    match = {"/api/v1/series", {"GET"}};
  } else if (n == 2 && r[0] == "series") {
    match = {"/api/v1/series/{id}", {"GET"}};
  } else if (n == 1 && r[0] == "jobs") {
    match = {"/api/v1/jobs", {"GET", "POST"}};
  } else if (n == 2 && r[0] == "jobs") {
    match = {"/api/v1/jobs/{id}", {"GET", "DELETE"}};
  } else if (n == 3 && r[0] == "jobs" && r[2] == "result") {
    match = {"/api/v1/jobs/{id}/result", {"GET"}};
  } else if (n == 3 && r[0] == "jobs" && r[2] == "result.gcode") {
    match = {"/api/v1/jobs/{id}/result.gcode", {"GET"}};
  } else if (n == 4 && r[0] == "jobs" && r[2] == "plot") {
    match = {"/api/v1/jobs/{id}/plot/{series}", {"GET"}};
  } else {
    HttpResponse response = error_response(404, "not_found", "", "no such API route");
    response.route = "unknown";
    return response;
  }

  HttpResponse response = [&]() -> HttpResponse {
    if (std::find(match.methods.begin(), match.methods.end(), method) == match.methods.end()) {
      return method_not_allowed(match.methods);
    }
    if (method == "POST") {
      // POST /plants also takes a measured FRF as CSV text, measurements a CSV table.
      const bool csv_allowed =
          match.route == "/api/v1/plants" || match.route == "/api/v1/jobs/{id}/measurements";
      if (!is_json_media_type(request.header("content-type")) &&
          !(csv_allowed && routes::is_csv_media_type(request.header("content-type")))) {
        return error_response(415, "unsupported_media_type", "",
                              csv_allowed
                                  ? "the body must be JSON (Content-Type: "
                                    "application/json) or text/csv"
                                  : "the body must be JSON (Content-Type: application/json)");
      }
      if (request.body.size() > config_.limits.max_body_bytes) {
        return error_response(
            413, "too_large", "",
            "the body exceeds " + std::to_string(config_.limits.max_body_bytes) + " bytes");
      }
    }
    // Ids name files on disk: anything but [A-Za-z0-9_-] cannot exist, so it is simply 404.
    if (n >= 2 && !store::Store::is_safe_id(r[1])) {
      return routes::not_found(r[0] == "plants"   ? "plant"
                               : r[0] == "series" ? "series"
                                                  : "job",
                               r[1]);
    }
    // Another tenant's job or plant does not exist for this caller: 404, as for a wrong id.
    if (n >= 2 && r[0] == "jobs" && !caller.sees(jobs_.owner(r[1]).value_or(""))) {
      return routes::not_found("job", r[1]);
    }
    if (n >= 2 && r[0] == "plants") {
      const auto plant = plants_.find(r[1]);
      if (plant && !caller.sees(plant->owner)) return routes::not_found("plant", r[1]);
    }
    if (n >= 4 && r[2] == "measurements" && !store::Store::is_safe_id(r[3])) {
      return routes::not_found("measurement", r[3]);
    }
    const std::string& route = match.route;
    if (route == "/api/v1/health") return health();
    if (route == "/api/v1/metrics") return metrics();
    if (route == "/api/v1/whoami") {
      // The dashboard shows who it is signed in as.
      return json_response(200, {{"access", config_.tenants.empty() ? "open" : "tokens"},
                                 {"tenant", caller.tenant.empty() ? json() : json(caller.tenant)},
                                 {"admin", caller.admin}});
    }
    if (route == "/api/v1/plants") {
      return method == "POST" ? routes::post_plant(context, request, target)
                              : routes::list_plants(context);
    }
    if (route == "/api/v1/plants/{id}") {
      return method == "GET" ? routes::get_plant(context, r[1])
                             : routes::delete_plant(context, r[1]);
    }
    if (route == "/api/v1/plants/{id}/frequency_response") {
      return routes::get_frequency_response(context, r[1], target);
    }
    if (route == "/api/v1/plants/{id}/versions") return routes::list_plant_versions(context, r[1]);
    if (route == "/api/v1/plants/{id}/versions/{version}") {
      return routes::get_plant_version(context, r[1], r[3]);
    }
    if (route == "/api/v1/jobs/{id}/measurements") {
      return method == "POST" ? routes::post_measurement(context, r[1], request, target)
                              : routes::list_measurements(context, r[1]);
    }
    if (route == "/api/v1/jobs/{id}/measurements/{mid}") {
      return routes::get_measurement(context, r[1], r[3]);
    }
    if (route == "/api/v1/jobs/{id}/measurements/{mid}/plot") {
      return routes::get_measurement_plot(context, r[1], r[3], target);
    }
    if (route == "/api/v1/series") return routes::list_series(context);
    if (route == "/api/v1/series/{id}") return routes::get_series(context, r[1]);
    if (route == "/api/v1/jobs") {
      return method == "POST" ? routes::post_job(context, request)
                              : routes::list_jobs(context, target);
    }
    if (route == "/api/v1/jobs/{id}") {
      return method == "GET" ? routes::get_job(context, r[1]) : routes::delete_job(context, r[1]);
    }
    if (route == "/api/v1/jobs/{id}/result") {
      return routes::get_result(context, r[1], request, target);
    }
    if (route == "/api/v1/jobs/{id}/result.gcode") {
      return routes::get_result_gcode(context, r[1], target);
    }
    return routes::get_plot(context, r[1], r[3], target);
  }();
  response.route = match.route;
  return response;
}

}  // namespace quell::service
