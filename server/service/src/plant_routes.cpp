// /api/v1/plants: C1 plants stored for use by id in jobs. Measured plants ("frf", "io_data",
// or an FRF as CSV text) are fitted here, on the handler thread (not the I/O thread): the fit
// is bounded by ServiceLimits::max_fit_points / max_fit_work (tens of ms for the usual few
// hundred points, ~1 s at the bound), and the client waits for its 201 with the fitted modes
// anyway, so the job queue would only add a poll and a second kind of job.
#include <cctype>
#include <charconv>
#include <cmath>
#include <memory>
#include <string_view>
#include <utility>

#include "quell/codec/frf_codec.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/limits.hpp"
#include "quell/codec/mimo_codec.hpp"
#include "quell/error.hpp"
#include "quell/service/frequency_response.hpp"
#include "routes.hpp"

namespace quell::service::routes {
namespace {

using nlohmann::json;

HttpResponse created(const std::shared_ptr<const PlantEntry>& entry) {
  HttpResponse response = json_response(201, entry->record_json);
  response.headers.emplace_back("Location", "/api/v1/plants/" + entry->id);
  return response;
}

// Validates, bounds, fits and stores a measured plant. `prefix` is where the model's fields
// live in the request ("model." for JSON, "" for CSV, whose model fields are query parameters).
HttpResponse store_measured(const Context& context, std::string name, codec::MeasuredModel input,
                            const std::string& prefix) {
  codec::FrfPlant plant;
  try {
    try {
      validate(input.measurement, input.options);
    } catch (const InvalidInput& error) {
      throw prefix.empty() ? error : error.at(prefix.substr(0, prefix.size() - 1));
    }
    const ServiceLimits& limits = context.config.limits;
    const std::size_t points = codec::points_in_band(input.measurement);
    if (points > limits.max_fit_points) {
      throw InvalidInput(prefix + (input.source == "io_data" ? "segment_length" : "frequency_hz"),
                         std::to_string(points) + " points to fit, more than this service's " +
                             std::to_string(limits.max_fit_points) +
                             " (narrow band_hz or thin the measurement)");
    }
    const auto modes = static_cast<std::size_t>(input.options.modes);
    if (points * modes * modes > limits.max_fit_work) {
      throw InvalidInput(prefix + "modes",
                         "fitting " + std::to_string(modes) + " modes to " +
                             std::to_string(points) +
                             " points is more than this service does "
                             "per request (points x modes^2 <= " +
                             std::to_string(limits.max_fit_work) +
                             "): fewer modes, a narrower band_hz or fewer points");
    }
    plant = codec::fit_frf_plant(std::move(input.measurement), input.options);
    plant.source = input.source;
  } catch (const std::exception& invalid_plant) {
    return invalid("invalid_field", invalid_plant);
  }
  codec::PlantRecord record;
  record.name = std::move(name);
  record.model = plant.fitted;
  auto measurement = std::make_shared<PlantMeasurement>();
  measurement->fit = codec::fit_quality_to_json(plant);
  measurement->frf = std::move(plant.measurement);
  return created(context.plants.add(std::move(record), std::nullopt, std::move(measurement),
                                    context.caller.tenant));
}

// A coupled group's plant identified from an FRF matrix ("model": {"type": "frf_matrix"}): the
// budgets of a single FRF, counted over every channel (frequencies x channels, and that times
// modes^2), so one request costs no more than the largest SISO fit.
HttpResponse store_frf_matrix(const Context& context, const json& body) {
  codec::PlantRecord record;
  auto measurement = std::make_shared<PlantMeasurement>();
  try {
    for (const auto& [key, value] : body.items())
      if (key != "name" && key != "model")
        throw InvalidInput(key, "unknown field; allowed fields: name, model");
    if (body.contains("name")) {
      if (!body["name"].is_string() ||
          body["name"].get<std::string>().size() > codec::kMaxNameLength)
        throw InvalidInput("name", "expected a string of at most " +
                                       std::to_string(codec::kMaxNameLength) + " characters");
      record.name = body["name"].get<std::string>();
    }
    codec::FrfMatrixInput input;
    try {
      input = codec::read_frf_matrix(body["model"]);
      validate(input.measurement, input.options);
    } catch (const InvalidInput& error) {
      throw error.at("model");
    }
    const ServiceLimits& limits = context.config.limits;
    const std::size_t channels =
        input.measurement.response.size() * input.measurement.response.size();
    const std::size_t values = input.measurement.frequency_hz.size() * channels;
    if (values > limits.max_fit_points) {
      throw InvalidInput("model.frequency_hz",
                         std::to_string(input.measurement.frequency_hz.size()) + " frequencies x " +
                             std::to_string(channels) + " channels = " + std::to_string(values) +
                             " values to fit, more than this service's " +
                             std::to_string(limits.max_fit_points) + " (thin the measurement)");
    }
    const auto modes = static_cast<std::size_t>(input.options.modes);
    if (values * modes * modes > limits.max_fit_work) {
      throw InvalidInput("model.modes", "fitting " + std::to_string(modes) + " modes to " +
                                            std::to_string(values) +
                                            " values is more than this service does per request "
                                            "(frequencies x channels x modes^2 <= " +
                                            std::to_string(limits.max_fit_work) + ")");
    }
    const MimoModalFit fit = fit_mimo_modal_model(input.measurement, input.options);
    record.mimo = fit.model;
    measurement->fit = codec::mimo_fit_quality_to_json(fit);
  } catch (const std::exception& invalid_plant) {
    return invalid("invalid_field", invalid_plant);
  }
  return created(context.plants.add(std::move(record), std::nullopt, std::move(measurement),
                                    context.caller.tenant));
}

bool query_flag(const Target& target, const std::string& key) {
  const auto found = target.query.find(key);
  if (found == target.query.end()) return false;
  if (found->second == "true" || found->second == "1" || found->second.empty()) return true;
  if (found->second == "false" || found->second == "0") return false;
  throw InvalidInput(key, "expected true or false, got '" + found->second + "'");
}

// POST /plants with Content-Type text/csv: the FRF as CSV text, the rest as query parameters
// name, modes (required), band_hz=LOW,HIGH, unity_dc_gain, columns=real_imag|magnitude_phase.
HttpResponse post_plant_csv(const Context& context, const HttpRequest& request,
                            const Target& target) {
  codec::MeasuredModel input;
  std::string name;
  try {
    const auto named = target.query.find("name");
    if (named != target.query.end()) {
      if (named->second.size() > codec::kMaxNameLength) {
        throw InvalidInput("name",
                           "longer than " + std::to_string(codec::kMaxNameLength) + " characters");
      }
      name = named->second;
    }
    if (target.query.find("modes") == target.query.end()) {
      throw InvalidInput("modes", "missing: the number of modes to fit (query ?modes=N)");
    }
    input.options.modes = static_cast<int>(query_size(target, "modes", 0, 1, kMaxFitModes));
    input.options.unity_dc_gain = query_flag(target, "unity_dc_gain");
    codec::CsvColumns columns = codec::CsvColumns::kAuto;
    if (const auto kind = target.query.find("columns"); kind != target.query.end()) {
      if (kind->second == "real_imag") {
        columns = codec::CsvColumns::kRealImag;
      } else if (kind->second == "magnitude_phase") {
        columns = codec::CsvColumns::kMagnitudePhase;
      } else if (kind->second != "auto") {
        throw InvalidInput(
            "columns", "expected auto, real_imag or magnitude_phase, got '" + kind->second + "'");
      }
    }
    input.measurement = codec::frf_from_csv(request.body, columns);
    if (const auto band = target.query.find("band_hz"); band != target.query.end()) {
      const std::string& text = band->second;
      const auto comma = text.find(',');
      double low = 0, high = 0;
      const auto parse = [&](std::string_view part, double& value) {
        const auto [end, error] = std::from_chars(part.data(), part.data() + part.size(), value);
        return error == std::errc{} && end == part.data() + part.size() && std::isfinite(value) &&
               value >= 0;
      };
      if (comma == std::string::npos || !parse(std::string_view(text).substr(0, comma), low) ||
          !parse(std::string_view(text).substr(comma + 1), high)) {
        throw InvalidInput("band_hz", "expected LOW,HIGH in Hz (numbers >= 0), got '" + text + "'");
      }
      input.measurement.band_hz = {{low, high}};
    }
    input.source = "frf";
  } catch (const std::exception& invalid_csv) {
    return invalid("invalid_field", invalid_csv);
  }
  return store_measured(context, std::move(name), std::move(input), "");
}

}  // namespace

bool is_csv_media_type(std::optional<std::string_view> content_type) {
  if (!content_type) return false;
  std::string type(content_type->substr(0, content_type->find(';')));
  for (char& c : type) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  while (!type.empty() && type.back() == ' ') type.pop_back();
  return type == "text/csv";
}

HttpResponse post_plant(const Context& context, const HttpRequest& request, const Target& target) {
  if (is_csv_media_type(request.header("content-type"))) {
    return post_plant_csv(context, request, target);
  }
  HttpResponse error;
  const auto body = parse_body(request, error);
  if (!body) return error;
  if (body->is_object() && body->contains("model") && codec::is_measured_model((*body)["model"])) {
    codec::MeasuredPlantInput input;
    try {
      input = codec::read_measured_plant(*body);
    } catch (const std::exception& invalid_plant) {
      return invalid("invalid_field", invalid_plant);
    }
    return store_measured(context, std::move(input.name), std::move(input.model), "model.");
  }
  if (body->is_object() && body->contains("model") && codec::is_frf_matrix_model((*body)["model"]))
    return store_frf_matrix(context, *body);
  codec::PlantRecord record;
  try {
    const bool mimo =
        body->is_object() && body->contains("model") && codec::is_mimo_model((*body)["model"]);
    record = mimo ? codec::mimo_plant_from_json(*body) : codec::plant_from_json(*body);
  } catch (const std::exception& invalid_plant) {
    return invalid("invalid_field", invalid_plant);
  }
  return created(context.plants.add(std::move(record), std::nullopt, {}, context.caller.tenant));
}

HttpResponse list_plants(const Context& context) {
  json plants = json::array();
  for (const auto& entry : context.plants.list()) {
    if (context.caller.sees(entry->owner)) plants.push_back(entry->record_json);
  }
  return json_response(200, {{"plants", std::move(plants)}});
}

HttpResponse get_plant(const Context& context, const std::string& id) {
  const auto entry = context.plants.find(id);
  if (!entry) return not_found("plant", id);
  return json_response(200, entry->detail_json());
}

HttpResponse list_plant_versions(const Context& context, const std::string& id) {
  const auto entry = context.plants.find(id);
  if (!entry) return not_found("plant", id);
  json versions = json::array();
  for (const auto& version : entry->versions) versions.push_back(version->version_json);
  return json_response(200, {{"id", id}, {"versions", std::move(versions)}});
}

HttpResponse get_plant_version(const Context& context, const std::string& id,
                               const std::string& version) {
  const auto entry = context.plants.find(id);
  if (!entry) return not_found("plant", id);
  int number = 0;
  const auto [end, parse_error] =
      std::from_chars(version.data(), version.data() + version.size(), number);
  const auto found = parse_error == std::errc{} && end == version.data() + version.size()
                         ? entry->version(number)
                         : nullptr;
  if (!found) {
    return error_response(404, "not_found", "",
                          "plant '" + id + "' has no version '" + version + "' (versions 1 to " +
                              std::to_string(entry->newest_version()) + ")");
  }
  json body = found->version_json;
  body["id"] = id;
  return json_response(200, body);
}

HttpResponse delete_plant(const Context& context, const std::string& id) {
  // Jobs already accepted keep a copy of their plants, so removing one never breaks them.
  if (!context.plants.remove(id)) return not_found("plant", id);
  HttpResponse response;
  response.status = 204;
  response.content_type.clear();
  return response;
}

HttpResponse get_frequency_response(const Context& context, const std::string& id,
                                    const Target& target) {
  const auto entry = context.plants.find(id);
  if (!entry) return not_found("plant", id);
  if (entry->record.mimo) {
    return error_response(400, "invalid_field", "id",
                          "plant '" + id +
                              "' is a MIMO plant: its frequency response per channel is not "
                              "served yet (GET /plants/{id} gives the model)");
  }
  try {
    const double f_min = query_number(target, "f_min", 1.0);
    const double f_max = query_number(target, "f_max", 1000.0);
    const std::size_t max_points = context.config.limits.max_frequency_points;
    const std::size_t points =
        query_size(target, "points", context.config.limits.default_frequency_points, 2, max_points);
    json body = frequency_response_json(entry->record.model, f_min, f_max, points);
    if (entry->measurement) {
      body["measurement"] =
          measurement_response_json(entry->measurement->frf, body, f_min, f_max, max_points);
      body["fit"] = entry->measurement->fit;
    }
    body["id"] = id;
    return json_response(200, body);
  } catch (const InvalidInput& error) {
    return invalid("invalid_query", error);
  }
}

}  // namespace quell::service::routes
