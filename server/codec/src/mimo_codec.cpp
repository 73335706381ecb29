// C1 MIMO plants (stored for coupled groups) and the "frf_matrix" measurement (mimo_codec.hpp).
#include "quell/codec/mimo_codec.hpp"

#include <string>
#include <vector>

#include "coupled_codec.hpp"
#include "json_node.hpp"
#include "quell/codec/frf_codec.hpp"
#include "quell/codec/limits.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using detail::JsonNode;
using nlohmann::json;

json vector_json(const Eigen::VectorXd& v) {
  return json(std::vector<double>(v.data(), v.data() + v.size()));
}

json to_json(const MimoStateSpaceModel& ss) {
  json out = {{"type", "mimo_state_space"},
              {"a", detail::matrix_to_json(ss.a)},
              {"b", detail::matrix_to_json(ss.b)},
              {"c", detail::matrix_to_json(ss.c)}};
  if (ss.d.size() > 0) out["d"] = detail::matrix_to_json(ss.d);
  if (ss.sample_time_s) out["sample_time_s"] = *ss.sample_time_s;
  return out;
}

json to_json(const MimoModalModel& modal) {
  json modes = json::array();
  for (const MimoMode& m : modal.modes) {
    json mode = {{"frequency_hz", m.frequency_hz},
                 {"damping_ratio", m.damping_ratio},
                 {"input_shape", vector_json(m.input_shape)},
                 {"output_shape", vector_json(m.output_shape)}};
    if (m.output_velocity_shape.size() > 0)
      mode["output_velocity_shape"] = vector_json(m.output_velocity_shape);
    if (m.input_velocity_shape.size() > 0)
      mode["input_velocity_shape"] = vector_json(m.input_velocity_shape);
    modes.push_back(std::move(mode));
  }
  return {{"type", "mimo_modal"}, {"modes", std::move(modes)}};
}

std::string type_of(const json& model) {
  if (!model.is_object() || !model.contains("type") || !model["type"].is_string()) return {};
  return model["type"].get<std::string>();
}

// real[i][j] / imag[i][j]: outputs x inputs arrays of one value per frequency.
void read_parts(const JsonNode& real, const JsonNode& imag, std::size_t frequencies,
                FrfMatrixData& frf) {
  const std::size_t outputs = real.expect_array(kMaxAxes);
  if (imag.expect_array(kMaxAxes) != outputs)
    imag.fail("has " + std::to_string(imag.value().size()) + " rows, real has " +
              std::to_string(outputs));
  const std::size_t budget = kMaxFrfPoints;  // values over all channels
  frf.response.assign(outputs, {});
  for (std::size_t i = 0; i < outputs; ++i) {
    const JsonNode re_row = real.element(i), im_row = imag.element(i);
    const std::size_t inputs = re_row.expect_array(kMaxAxes);
    if (im_row.expect_array(kMaxAxes) != inputs)
      im_row.fail("has " + std::to_string(im_row.value().size()) + " channels, real[" +
                  std::to_string(i) + "] has " + std::to_string(inputs));
    if (outputs * inputs * frequencies > budget)
      real.fail("holds more than " + std::to_string(budget) +
                " values (frequencies x channels): thin the measurement");
    frf.response[i].resize(inputs);
    for (std::size_t j = 0; j < inputs; ++j) {
      const JsonNode re = re_row.element(j), im = im_row.element(j);
      const std::size_t n = re.expect_array(budget);
      if (n != frequencies)
        re.fail("has " + std::to_string(n) + " values, frequency_hz has " +
                std::to_string(frequencies) + " (one frequency grid for every channel)");
      if (im.expect_array(budget) != n)
        im.fail("has " + std::to_string(im.value().size()) + " values, frequency_hz has " +
                std::to_string(frequencies) + " (one frequency grid for every channel)");
      auto& h = frf.response[i][j];
      h.reserve(n);
      for (std::size_t k = 0; k < n; ++k) h.emplace_back(re.number_at(k), im.number_at(k));
    }
  }
}

}  // namespace

bool is_mimo_model(const json& model) {
  const std::string type = type_of(model);
  return type == "mimo_state_space" || type == "mimo_modal";
}

int mimo_axes(const MimoPlantModel& model) {
  if (const auto* ss = std::get_if<MimoStateSpaceModel>(&model))
    return static_cast<int>(ss->b.cols());
  const auto& modal = std::get<MimoModalModel>(model);
  return modal.modes.empty() ? 0 : static_cast<int>(modal.modes.front().input_shape.size());
}

MimoPlantModel mimo_plant_model_from_json(const json& model) {
  MimoPlantModel plant = detail::read_mimo_model(JsonNode(model, ""));
  quell::validate(plant, mimo_axes(plant));  // square: the outputs must match the inputs
  return plant;
}

json mimo_plant_model_to_json(const MimoPlantModel& model) {
  return std::visit([](const auto& form) { return to_json(form); }, model);
}

PlantRecord mimo_plant_from_json(const json& plant) {
  const JsonNode node(plant, "");
  node.expect_object({"name", "model", "fit"});  // "fit": what quell identify prints
  PlantRecord record;
  if (const auto name = node.optional("name")) record.name = name->string(kMaxNameLength);
  try {
    record.mimo = mimo_plant_model_from_json(node.required("model").value());
  } catch (const InvalidInput& error) {
    throw error.at("model");
  }
  return record;
}

bool is_frf_matrix_model(const json& model) {
  return type_of(model) == "frf_matrix";
}

FrfMatrixInput read_frf_matrix(const json& model) {
  const JsonNode node(model, "");
  node.expect_object({"type", "frequency_hz", "real", "imag", "modes"});
  FrfMatrixInput input;
  const JsonNode frequency = node.required("frequency_hz");
  const std::size_t n = frequency.expect_array(kMaxFrfPoints);
  for (std::size_t k = 0; k < n; ++k)
    input.measurement.frequency_hz.push_back(frequency.number_at(k));
  read_parts(node.required("real"), node.required("imag"), n, input.measurement);
  input.options.modes = static_cast<int>(node.required("modes").integer(1, kMaxFitModes));
  return input;
}

json mimo_fit_quality_to_json(const MimoModalFit& fit) {
  json channels = json::array();
  for (const ChannelFitQuality& c : fit.quality.per_channel)
    channels.push_back(
        {{"output", c.output}, {"input", c.input}, {"relative_rms_error", c.relative_rms_error}});
  json modes = json::array();
  for (std::size_t k = 0; k < fit.model.modes.size(); ++k)
    modes.push_back({{"frequency_hz", fit.model.modes[k].frequency_hz},
                     {"damping_ratio", fit.model.modes[k].damping_ratio},
                     {"rank_one_residual", fit.quality.rank_one_residual[k]}});
  return {{"method", "stacked_vector_fitting"},
          {"relative_rms_error", fit.quality.relative_rms_error},
          {"points", fit.quality.points},
          {"channels", fit.quality.per_channel.size()},
          {"iterations", fit.quality.iterations},
          {"converged", fit.quality.converged},
          {"per_channel", std::move(channels)},
          {"per_mode", std::move(modes)}};
}

json identified_mimo_plant_to_json(const std::string& name, const MimoModalFit& fit) {
  json out = json::object();
  if (!name.empty()) out["name"] = name;
  out["model"] = to_json(fit.model);
  out["fit"] = mimo_fit_quality_to_json(fit);
  return out;
}

}  // namespace quell::codec
