// The REST API of contract C5 as a pure function of a request (plus the service's state):
// the HTTP layer only moves bytes, so every route is testable without sockets.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "quell/service/http_message.hpp"
#include "quell/service/job_manager.hpp"
#include "quell/service/measurement_registry.hpp"
#include "quell/service/metrics.hpp"
#include "quell/service/plant_registry.hpp"
#include "quell/service/service_config.hpp"
#include "quell/service/solver.hpp"
#include "quell/service/static_files.hpp"
#include "quell/store/store.hpp"

namespace quell::service {

class Service {
 public:
  /// Opens the data directory; nothing runs until start().
  explicit Service(ServiceConfig config, SolveFunction solve = core_solver());

  /// Loads plants and jobs from disk (re-queueing unfinished jobs) and starts the workers.
  /// Returns messages worth logging (skipped files, re-queued jobs).
  std::vector<std::string> start();

  /// Routes one request as the tenant its Authorization header names (401/403 when it may
  /// not). Never throws: failures become JSON error responses.
  HttpResponse handle(const HttpRequest& request);
  /// Routes one request as `caller`, without looking at its headers (in-process callers).
  HttpResponse handle_as(const HttpRequest& request, const Caller& caller);

  /// Checks a request's method, target and headers only, so that the HTTP layer can refuse
  /// before it reads (or asks for, Expect: 100-continue) a body.
  Authorization authorize(const HttpRequest& head) const {
    return service::authorize(config_.tenants, head);
  }

  /// Queues a parsed C2 job exactly as POST /api/v1/jobs does (same validation, same queue,
  /// same responses); for fronts that are not HTTP (DDS). Never throws.
  HttpResponse submit_job(const nlohmann::json& body);

  /// Requests cheap enough to answer on an I/O thread (health, metrics); everything else is
  /// handed to a handler pool by the HTTP layer.
  static bool is_quick(const HttpRequest& request);

  /// Called by the HTTP layer once per response (including ones it made itself, such as 413
  /// from the parser): counts it in /metrics and writes the request's log line.
  void record(const std::string& method, const std::string& target, const std::string& remote,
              const HttpResponse& response, double seconds);

  /// Stops accepting jobs and waits up to `grace` for running ones (see JobManager::drain).
  bool drain(std::chrono::milliseconds grace) { return jobs_.drain(grace); }

  const ServiceConfig& config() const { return config_; }
  PlantRegistry& plants() { return plants_; }
  ServiceMetrics& metrics() { return metrics_; }
  JobManager& jobs() { return jobs_; }

 private:
  HttpResponse route(const HttpRequest& request, const Caller& caller);

  const ServiceConfig config_;
  const std::chrono::steady_clock::time_point started_;
  std::unique_ptr<store::Store> store_;  ///< the FileStore, or PostgresStore with --store
  ServiceMetrics metrics_;
  PlantRegistry plants_;
  MeasurementRegistry measurements_;
  JobManager jobs_;
  StaticFiles static_files_;
  /// What start() found in --data: damaged outcomes and results (run again), jobs re-queued,
  /// warnings logged. Shown in /health and /metrics.
  nlohmann::json startup_ = nlohmann::json::object();
};

}  // namespace quell::service
