// C7 measurement JSON -> MeasurementInput, and C2 "learn_from".
#include "quell/codec/measurement_codec.hpp"

#include "json_node.hpp"
#include "quell/codec/limits.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using detail::JsonNode;
using nlohmann::json;

Eigen::VectorXd read_samples(const JsonNode& node) {
  const std::size_t size = node.expect_array(kMaxSamplesPerAxis);
  Eigen::VectorXd samples(static_cast<Eigen::Index>(size));
  for (std::size_t i = 0; i < size; ++i) samples[static_cast<Eigen::Index>(i)] = node.number_at(i);
  return samples;
}

bool read_bool(const JsonNode& node) {
  if (!node.value().is_boolean()) node.fail("expected true or false");
  return node.value().get<bool>();
}

MeasuredAxis read_axis(const JsonNode& axis) {
  axis.expect_object({"name", "quantity", "output", "command"});
  MeasuredAxis result;
  result.name = axis.required("name").string(kMaxNameLength);
  if (const auto quantity = axis.optional("quantity")) {
    const std::string name = quantity->string(kMaxNameLength);
    const auto parsed = measured_quantity_from_string(name);
    if (!parsed)
      quantity->fail("unknown quantity '" + name + "' (allowed: position, acceleration)");
    result.quantity = *parsed;
  }
  result.output = read_samples(axis.required("output"));
  if (const auto command = axis.optional("command")) result.command = read_samples(*command);
  return result;
}

}  // namespace

std::optional<MeasuredQuantity> measured_quantity_from_string(std::string_view name) {
  if (name == "position") return MeasuredQuantity::kPosition;
  if (name == "acceleration") return MeasuredQuantity::kAcceleration;
  return std::nullopt;
}

MeasurementInput measurement_from_json(const json& body) {
  const JsonNode root(body, "");
  root.expect_object({"sample_time_s", "job_id", "delay_samples", "update_plants", "axes"});
  MeasurementInput input;
  input.sample_time_s = root.required("sample_time_s").positive_number();
  if (const auto job_id = root.optional("job_id")) input.job_id = job_id->string(kMaxNameLength);
  if (const auto delay = root.optional("delay_samples")) {
    input.delay_samples = static_cast<long>(delay->integer(0, kMaxSamplesPerAxis));
  }
  if (const auto update = root.optional("update_plants")) input.update_plants = read_bool(*update);
  const JsonNode axes = root.required("axes");
  const std::size_t count = axes.expect_array(kMaxAxes);
  for (std::size_t i = 0; i < count; ++i) input.axes.push_back(read_axis(axes.element(i)));
  return input;
}

LearnFromSpec learn_from_from_json(const json& learn_from) {
  const JsonNode root(learn_from, "");
  root.expect_object({"job_id", "measurement", "gain", "regularization", "update_model"});
  LearnFromSpec spec;
  spec.job_id = root.required("job_id").string(kMaxNameLength);
  if (const auto measurement = root.optional("measurement")) {
    spec.measurement = measurement->string(kMaxNameLength);
  }
  if (const auto gain = root.optional("gain")) {
    const double value = gain->positive_number();
    if (value > 1) gain->fail("must be in (0, 1], got " + json(value).dump());
    spec.gain = value;
  }
  if (const auto regularization = root.optional("regularization")) {
    spec.regularization = regularization->non_negative_number();
  }
  if (const auto update = root.optional("update_model")) spec.update_model = read_bool(*update);
  return spec;
}

json learn_from_to_json(const LearnFromSpec& spec) {
  json object = {{"job_id", spec.job_id}, {"update_model", spec.update_model}};
  if (spec.measurement) object["measurement"] = *spec.measurement;
  if (spec.gain) object["gain"] = *spec.gain;
  if (spec.regularization) object["regularization"] = *spec.regularization;
  return object;
}

json learning_report_to_json(const LearningReport& report) {
  return {{"gain", report.gain},           {"regularization", report.regularization},
          {"noise_rms", report.noise_rms}, {"error_rms", report.error_rms},
          {"step_rms", report.step_rms},   {"projected_rms", report.projected_rms}};
}

}  // namespace quell::codec
