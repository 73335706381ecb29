// The handlers behind Service::route, one file per resource. Internal to quell::service.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

#include "measurement_analysis.hpp"
#include "quell/service/access.hpp"
#include "quell/service/http_message.hpp"
#include "quell/service/job_manager.hpp"
#include "quell/service/measurement_registry.hpp"
#include "quell/service/plant_registry.hpp"
#include "quell/service/service_config.hpp"
#include "quell/service/target.hpp"

namespace quell::service::routes {

struct Context {
  const ServiceConfig& config;
  PlantRegistry& plants;
  JobManager& jobs;
  MeasurementRegistry& measurements;
  const Caller& caller;  ///< who asks: new jobs and plants are its, lists show what it sees
};

// plant_routes.cpp
/// JSON C1 plant (measured types fitted) or, with Content-Type text/csv, an FRF as CSV text.
HttpResponse post_plant(const Context& context, const HttpRequest& request, const Target& target);
/// True for Content-Type text/csv (parameters ignored).
bool is_csv_media_type(std::optional<std::string_view> content_type);
HttpResponse list_plants(const Context& context);
HttpResponse get_plant(const Context& context, const std::string& id);
HttpResponse list_plant_versions(const Context& context, const std::string& id);
HttpResponse get_plant_version(const Context& context, const std::string& id,
                               const std::string& version);
HttpResponse delete_plant(const Context& context, const std::string& id);
HttpResponse get_frequency_response(const Context& context, const std::string& id,
                                    const Target& target);

// job_routes.cpp
HttpResponse post_job(const Context& context, const HttpRequest& request);
/// The part of post_job after the body is parsed (also used by the DDS front end).
HttpResponse submit_job(const Context& context, const nlohmann::json& body);

/// What a job carries beyond its C2 body (learn_from jobs; job_record.hpp).
struct QueuedJobExtras {
  nlohmann::json learning;      ///< array: LearningStep JSON or null per axis; null: none
  nlohmann::json annotations;   ///< series, learn_from, axes[i].plant / learning; null: root
  nlohmann::json plant_copies;  ///< {"<id>": {"<v>": C1}} of a source job, for deleted plants
};
/// Validates a C2 body without learn_from, pins its plant versions and queues it.
HttpResponse queue_job(const Context& context, const nlohmann::json& body, QueuedJobExtras extras);

// learning_routes.cpp
/// A C2 body with "learn_from": expanded from the source job and its measurement, then queued.
HttpResponse submit_learning_job(const Context& context, const nlohmann::json& body);

// measurement_routes.cpp
HttpResponse post_measurement(const Context& context, const std::string& job_id,
                              const HttpRequest& request, const Target& target);
HttpResponse list_measurements(const Context& context, const std::string& job_id);
HttpResponse get_measurement(const Context& context, const std::string& job_id,
                             const std::string& measurement_id);
HttpResponse get_measurement_plot(const Context& context, const std::string& job_id,
                                  const std::string& measurement_id, const Target& target);

/// The succeeded job `job_id` with its result and plants, or the refusal through `error`:
/// 404 unknown job, 409 not succeeded (code "not_succeeded"; `field` names the request field
/// that named the job, "" for the URL).
std::optional<ExecutedJob> find_executed_job(const Context& context, const std::string& job_id,
                                             const std::string& field, HttpResponse& error);

// series_routes.cpp
HttpResponse list_series(const Context& context);
HttpResponse get_series(const Context& context, const std::string& id);
HttpResponse list_jobs(const Context& context, const Target& target);
HttpResponse get_job(const Context& context, const std::string& id);
HttpResponse delete_job(const Context& context, const std::string& id);

// result_routes.cpp
HttpResponse get_result(const Context& context, const std::string& id, const HttpRequest& request,
                        const Target& target);
/// GET /jobs/{id}/result.gcode?chord_tolerance_mm=: a toolpath job's command as G-code.
HttpResponse get_result_gcode(const Context& context, const std::string& id, const Target& target);
HttpResponse get_plot(const Context& context, const std::string& id, const std::string& series,
                      const Target& target);

// route_support.cpp
/// Query parameter `key` as an integer in [min, max], `fallback` when absent. Throws
/// quell::InvalidInput(key, ...) otherwise.
std::size_t query_size(const Target& target, const std::string& key, std::size_t fallback,
                       std::size_t min, std::size_t max);
/// The plot endpoints' `max_points` (the configured default and bounds), or a 400 response
/// (returned through `error`).
std::optional<std::size_t> plot_max_points(const Context& context, const Target& target,
                                           HttpResponse& error);
/// Query parameter `key` as a finite number, `fallback` when absent.
double query_number(const Target& target, const std::string& key, double fallback);
/// The body as JSON, or a 400 response (returned through `error`).
std::optional<nlohmann::json> parse_body(const HttpRequest& request, HttpResponse& error);
HttpResponse not_found(const std::string& what, const std::string& id);
/// 400 from an InvalidInput: {"code": code, "field": field, "message": problem}.
HttpResponse invalid(const std::string& code, const std::exception& error);

}  // namespace quell::service::routes
