// C1 measured plants: "frf" and "io_data" model objects, fitted to Eq. 1 on parse.
#include "quell/codec/frf_codec.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "json_node.hpp"
#include "quell/codec/enums.hpp"
#include "quell/codec/limits.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using detail::JsonNode;
using nlohmann::json;

std::vector<double> read_numbers(const JsonNode& node, std::size_t max_size) {
  const std::size_t size = node.expect_array(max_size);
  std::vector<double> values;
  values.reserve(size);
  for (std::size_t i = 0; i < size; ++i) values.push_back(node.number_at(i));
  return values;
}

std::pair<double, double> read_band(const JsonNode& node) {
  const std::size_t size = node.expect_array(2);
  if (size != 2) node.fail("expected [low, high] in Hz, got " + std::to_string(size) + " entries");
  return {node.element(0).non_negative_number(), node.element(1).non_negative_number()};
}

FitOptions read_fit_options(const JsonNode& model) {
  FitOptions options;
  options.modes = static_cast<int>(model.required("modes").integer(1, kMaxFitModes));
  if (const auto unity = model.optional("unity_dc_gain")) {
    if (!unity->value().is_boolean()) {
      unity->fail("expected a boolean, got " + std::string(detail::json_type_name(unity->value())));
    }
    options.unity_dc_gain = unity->value().get<bool>();
  }
  return options;
}

FrfData read_frf(const JsonNode& model) {
  model.expect_object({"type", "frequency_hz", "real", "imag", "magnitude_db", "phase_deg", "modes",
                       "band_hz", "weights", "unity_dc_gain", "sample_time_s"});
  FrfData frf;
  frf.frequency_hz = read_numbers(model.required("frequency_hz"), kMaxFrfPoints);
  const bool cartesian = model.has("real") || model.has("imag");
  const bool polar = model.has("magnitude_db") || model.has("phase_deg");
  if (cartesian && polar) {
    model.required(model.has("magnitude_db") ? "magnitude_db" : "phase_deg")
        .fail("give either real and imag, or magnitude_db and phase_deg, not both");
  }
  if (polar) {
    const JsonNode magnitude_node = model.required("magnitude_db");
    const JsonNode phase_node = model.required("phase_deg");
    const std::vector<double> magnitude_db = read_numbers(magnitude_node, kMaxFrfPoints);
    const std::vector<double> phase_deg = read_numbers(phase_node, kMaxFrfPoints);
    if (magnitude_db.size() != frf.frequency_hz.size()) {
      magnitude_node.fail("has " + std::to_string(magnitude_db.size()) +
                          " entries, frequency_hz has " + std::to_string(frf.frequency_hz.size()));
    }
    if (phase_deg.size() != frf.frequency_hz.size()) {
      phase_node.fail("has " + std::to_string(phase_deg.size()) + " entries, frequency_hz has " +
                      std::to_string(frf.frequency_hz.size()));
    }
    for (std::size_t k = 0; k < magnitude_db.size(); ++k) {
      const std::complex<double> g =
          std::polar(std::pow(10.0, magnitude_db[k] / 20), phase_deg[k] * std::numbers::pi / 180);
      frf.real.push_back(g.real());
      frf.imag.push_back(g.imag());
    }
  } else {
    frf.real = read_numbers(model.required("real"), kMaxFrfPoints);
    frf.imag = read_numbers(model.required("imag"), kMaxFrfPoints);
  }
  if (const auto weights = model.optional("weights")) {
    frf.weights = read_numbers(*weights, kMaxFrfPoints);
  }
  if (const auto band = model.optional("band_hz")) frf.band_hz = read_band(*band);
  if (const auto ts = model.optional("sample_time_s")) frf.sample_time_s = ts->positive_number();
  return frf;
}

FrfData read_io_data(const JsonNode& model) {
  model.expect_object({"type", "sample_time_s", "input", "output", "modes", "segment_length",
                       "overlap", "band_hz", "unity_dc_gain"});
  const double ts = model.required("sample_time_s").positive_number();
  const std::vector<double> input = read_numbers(model.required("input"), kMaxIoSamples);
  const std::vector<double> output = read_numbers(model.required("output"), kMaxIoSamples);
  int segment_length = default_segment_length(input.size());
  if (const auto length = model.optional("segment_length")) {
    segment_length = static_cast<int>(length->integer(16, 1 << 20));
  }
  H1Options options;
  if (const auto overlap = model.optional("overlap")) options.overlap = overlap->number();
  FrfData frf = estimate_frf_h1(input, output, ts, segment_length, options);
  if (const auto band = model.optional("band_hz")) frf.band_hz = read_band(*band);
  return frf;
}

json pair_to_json(const std::pair<double, double>& band) {
  return json::array({band.first, band.second});
}

}  // namespace

bool is_measured_model(const json& model) {
  if (!model.is_object()) return false;
  const auto type = model.find("type");
  if (type == model.end() || !type->is_string()) return false;
  const auto parsed = enum_from_string<ModelType>(type->get<std::string>());
  return parsed == ModelType::kFrf || parsed == ModelType::kIoData;
}

MeasuredModel read_measured_model(const json& model) {
  const JsonNode node(model, "");
  node.expect_object();
  const JsonNode type_node = node.required("type");
  const std::string type = type_node.string(kMaxNameLength);
  const auto model_type = enum_from_string<ModelType>(type);
  if (model_type != ModelType::kFrf && model_type != ModelType::kIoData) {
    type_node.fail("expected 'frf' or 'io_data', got '" + type + "'");
  }
  const bool io_data = model_type == ModelType::kIoData;
  MeasuredModel measured;
  measured.measurement = io_data ? read_io_data(node) : read_frf(node);
  measured.options = read_fit_options(node);
  measured.source = type;
  return measured;
}

MeasuredPlantInput read_measured_plant(const json& plant) {
  const JsonNode node(plant, "");
  node.expect_object({"name", "model"});
  MeasuredPlantInput input;
  if (const auto name = node.optional("name")) input.name = name->string(kMaxNameLength);
  const JsonNode model = node.required("model");
  try {
    input.model = read_measured_model(model.value());
  } catch (const InvalidInput& error) {
    throw error.at("model");
  }
  return input;
}

std::size_t points_in_band(const FrfData& frf) {
  if (!frf.band_hz) return frf.frequency_hz.size();
  return static_cast<std::size_t>(
      std::count_if(frf.frequency_hz.begin(), frf.frequency_hz.end(),
                    [&](double f) { return f >= frf.band_hz->first && f <= frf.band_hz->second; }));
}

FrfPlant parse_frf_plant(const json& model) {
  MeasuredModel measured = read_measured_model(model);
  FrfPlant plant = fit_frf_plant(std::move(measured.measurement), measured.options);
  plant.source = measured.source;
  return plant;
}

FrfPlant fit_frf_plant(FrfData measurement, const FitOptions& options) {
  FrfPlant plant;
  ModalFit fit = fit_modal_model(measurement, options);
  plant.fitted = std::move(fit.model);
  plant.quality = std::move(fit.quality);
  plant.measurement = std::move(measurement);
  plant.options = options;
  plant.options.progress = nullptr;  // the caller's, not part of the plant
  plant.source = "frf";
  return plant;
}

json fit_quality_to_json(const FrfPlant& plant) {
  const FitQuality& q = plant.quality;
  json per_mode = json::array();
  for (std::size_t i = 0; i < q.per_mode.size() && i < plant.fitted.modes.size(); ++i) {
    const ModeFitQuality& m = q.per_mode[i];
    per_mode.push_back({{"frequency_hz", plant.fitted.modes[i].frequency_hz},
                        {"damping_ratio", plant.fitted.modes[i].damping_ratio},
                        {"band_hz", pair_to_json(m.band_hz)},
                        {"points", m.points},
                        {"relative_rms_error", m.relative_rms_error},
                        {"dc_gain", m.dc_gain}});
  }
  json fit = {{"method", "vector_fitting"},
              {"source", plant.source},
              {"modes", plant.options.modes},
              {"unity_dc_gain", plant.options.unity_dc_gain},
              {"relative_rms_error", q.relative_rms_error},
              {"weighted_rms_error", q.weighted_rms_error},
              {"band_hz", pair_to_json(q.band_hz)},
              {"points", q.points},
              {"iterations", q.iterations},
              {"converged", q.converged},
              {"refinement_steps", q.refinement_steps},
              {"dc_gain", q.dc_gain},
              {"per_mode", std::move(per_mode)}};
  const FrfData& m = plant.measurement;
  if (!m.coherence.empty()) {
    double min = 1, sum = 0;
    std::size_t count = 0;
    for (std::size_t k = 0; k < m.coherence.size(); ++k) {
      const double f = m.frequency_hz[k];
      if (f < q.band_hz.first || f > q.band_hz.second) continue;
      min = std::min(min, m.coherence[k]);
      sum += m.coherence[k];
      ++count;
    }
    if (count > 0) fit["coherence"] = {{"min", min}, {"mean", sum / static_cast<double>(count)}};
  }
  if (m.sample_time_s) fit["sample_time_s"] = *m.sample_time_s;
  return fit;
}

json frf_to_json(const FrfData& frf) {
  json object = {{"frequency_hz", frf.frequency_hz}, {"real", frf.real}, {"imag", frf.imag}};
  if (!frf.coherence.empty()) object["coherence"] = frf.coherence;
  if (!frf.weights.empty()) object["weights"] = frf.weights;
  if (frf.band_hz) object["band_hz"] = pair_to_json(*frf.band_hz);
  if (frf.sample_time_s) object["sample_time_s"] = *frf.sample_time_s;
  return object;
}

FrfData frf_from_json(const json& object) {
  const JsonNode node(object, "");
  node.expect_object(
      {"frequency_hz", "real", "imag", "coherence", "weights", "band_hz", "sample_time_s"});
  FrfData frf;
  frf.frequency_hz = read_numbers(node.required("frequency_hz"), kMaxFrfPoints);
  const std::size_t n = frf.frequency_hz.size();
  const auto same_size = [&](const char* key, std::vector<double>& into, bool required) {
    const auto child = required ? std::optional<JsonNode>(node.required(key)) : node.optional(key);
    if (!child) return;
    into = read_numbers(*child, kMaxFrfPoints);
    if (into.size() != n) {
      child->fail("has " + std::to_string(into.size()) + " entries, frequency_hz has " +
                  std::to_string(n));
    }
  };
  same_size("real", frf.real, true);
  same_size("imag", frf.imag, true);
  same_size("coherence", frf.coherence, false);
  same_size("weights", frf.weights, false);
  if (const auto band = node.optional("band_hz")) frf.band_hz = read_band(*band);
  if (const auto ts = node.optional("sample_time_s")) frf.sample_time_s = ts->positive_number();
  return frf;
}

json identified_plant_to_json(const std::string& name, const FrfPlant& plant,
                              bool include_measurement) {
  json object = json::object();
  if (!name.empty()) object["name"] = name;
  json modes = json::array();
  for (const Mode& mode : plant.fitted.modes) {
    modes.push_back({{"frequency_hz", mode.frequency_hz},
                     {"damping_ratio", mode.damping_ratio},
                     {"alpha", mode.alpha},
                     {"beta", mode.beta}});
  }
  object["model"] = {{"type", enum_to_string(ModelType::kModal)}, {"modes", std::move(modes)}};
  object["fit"] = fit_quality_to_json(plant);
  if (include_measurement) object["measurement"] = frf_to_json(plant.measurement);
  return object;
}

}  // namespace quell::codec
