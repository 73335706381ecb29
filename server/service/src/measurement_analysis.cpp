#include "measurement_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <variant>

#include "quell/codec/json_codec.hpp"
#include "quell/error.hpp"
#include "quell/service/job_record.hpp"
#include "quell/service/plot.hpp"

namespace quell::service {
namespace {

using nlohmann::json;

Eigen::VectorXd vector_of(const json& values) {
  const auto samples = values.get<std::vector<double>>();
  return Eigen::Map<const Eigen::VectorXd>(samples.data(),
                                           static_cast<Eigen::Index>(samples.size()));
}

std::vector<double> std_vector(const Eigen::VectorXd& values) {
  return {values.data(), values.data() + values.size()};
}

double rms(const Eigen::VectorXd& values) {
  return values.size() == 0 ? 0.0
                            : std::sqrt(values.squaredNorm() / static_cast<double>(values.size()));
}

double max_abs(const Eigen::VectorXd& values) {
  return values.size() == 0 ? 0.0 : values.cwiseAbs().maxCoeff();
}

json prediction_error_json(const PredictionError& error) {
  return {{"rms", error.rms}, {"max", error.max}, {"relative", error.relative}};
}

MeasuredQuantity quantity_of(const json& record_axis) {
  return codec::measured_quantity_from_string(record_axis.value("quantity", "position"))
      .value_or(MeasuredQuantity::kPosition);
}

// Normalized cross-correlation of the increments at lag `delay` (what estimate_delay reports
// for its own choice), for a delay the client gave.
double increment_correlation(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured,
                             long delay) {
  const Eigen::Index n = predicted.size() - delay - 1;
  if (n <= 0) return 0;
  const Eigen::VectorXd dp = predicted.segment(1, n) - predicted.segment(0, n);
  const Eigen::VectorXd dm = measured.segment(delay + 1, n) - measured.segment(delay, n);
  const double scale = std::sqrt(dp.squaredNorm() * dm.squaredNorm());
  return scale > 0 ? dp.dot(dm) / scale : 0.0;
}

// Second central difference (0 at the ends), as predict_measurement gives accelerations.
Eigen::VectorXd acceleration_of(const Eigen::VectorXd& position, double ts) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(position.size());
  for (Eigen::Index k = 1; k + 1 < position.size(); ++k) {
    out[k] = (position[k + 1] - 2 * position[k] + position[k - 1]) / (ts * ts);
  }
  return out;
}

}  // namespace

ExecutedJob executed_job(const std::string& id, const json& record, const json& result) {
  ExecutedJob job;
  job.id = id;
  job.sample_time_s = result.at("sample_time_s").get<double>();
  const CompensationJob decoded = job_from_record(record);
  const json annotations = record.value("annotations", json::object());
  const json& axes = result.at("axes");
  for (std::size_t a = 0; a < axes.size() && a < decoded.axes.size(); ++a) {
    ExecutedJob::Axis axis;
    axis.name = axes[a].at("name").get<std::string>();
    axis.desired = vector_of(axes[a].at("desired"));
    axis.command = vector_of(axes[a].at("command"));
    axis.predicted = vector_of(axes[a].at("predicted_output"));
    axis.control_points = vector_of(axes[a].at("control_points"));
    axis.plant = decoded.axes[a].plant;
    if (annotations.contains("axes") && a < annotations["axes"].size() &&
        annotations["axes"][a].contains("plant")) {
      const json& plant = annotations["axes"][a]["plant"];
      axis.plant_id = plant.at("id").get<std::string>();
      axis.plant_version = plant.at("version").get<int>();
    }
    job.axes.push_back(std::move(axis));
  }
  return job;
}

std::vector<std::size_t> match_measurement(const codec::MeasurementInput& input,
                                           const ExecutedJob& job, const ServiceLimits& limits) {
  if (input.job_id && *input.job_id != job.id) {
    throw InvalidInput("job_id", "belongs to another job ('" + *input.job_id + "'), not to job '" +
                                     job.id + "' of the URL");
  }
  if (std::abs(input.sample_time_s - job.sample_time_s) > 1e-9 * job.sample_time_s) {
    throw InvalidInput("sample_time_s", "is " + json(input.sample_time_s).dump() +
                                            " s; the job was sampled at " +
                                            json(job.sample_time_s).dump() + " s");
  }
  std::vector<std::size_t> order(job.axes.size(), input.axes.size());
  for (std::size_t i = 0; i < input.axes.size(); ++i) {
    const std::string field = indexed("axes", i);
    const auto found = std::find_if(job.axes.begin(), job.axes.end(), [&](const auto& axis) {
      return axis.name == input.axes[i].name;
    });
    if (found == job.axes.end()) {
      std::string names;
      for (const auto& axis : job.axes) names += (names.empty() ? "'" : ", '") + axis.name + "'";
      throw InvalidInput(field + ".name", "the job has no axis '" + input.axes[i].name +
                                              "' (its axes: " + names + ")");
    }
    const auto a = static_cast<std::size_t>(found - job.axes.begin());
    if (order[a] != input.axes.size()) {
      throw InvalidInput(field + ".name", "axis '" + input.axes[i].name +
                                              "' is measured twice (also axes[" +
                                              std::to_string(order[a]) + "])");
    }
    order[a] = i;
    const auto expected = static_cast<std::size_t>(found->command.size());
    const auto given = static_cast<std::size_t>(input.axes[i].output.size());
    // The job's own budget: a measurement is never larger than a job this service accepts.
    if (given > limits.max_samples_per_axis) {
      throw InvalidInput(field + ".output", "has " + std::to_string(given) +
                                                " samples; this service accepts at most " +
                                                std::to_string(limits.max_samples_per_axis) +
                                                " per axis");
    }
    if (given != expected) {
      throw InvalidInput(field + ".output",
                         "has " + std::to_string(given) + " samples; the job's command has " +
                             std::to_string(expected) + " (desired + settle hold)");
    }
    if (input.axes[i].command &&
        static_cast<std::size_t>(input.axes[i].command->size()) != expected) {
      throw InvalidInput(field + ".command",
                         "has " + std::to_string(input.axes[i].command->size()) +
                             " samples; the job's command has " + std::to_string(expected));
    }
  }
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    if (order[a] == input.axes.size()) {
      throw InvalidInput("axes", "axis '" + job.axes[a].name +
                                     "' of the job is not measured (every axis must be, once)");
    }
  }
  const auto samples = job.axes.empty() ? 0 : job.axes.front().command.size();
  if (input.delay_samples && 2 * (samples - *input.delay_samples) < samples) {
    throw InvalidInput("delay_samples", "a delay of " + std::to_string(*input.delay_samples) +
                                            " samples leaves less than half of the " +
                                            std::to_string(samples) + " samples");
  }
  if (!input.delay_samples && samples < 40) {
    throw InvalidInput("delay_samples", "the job has too few samples (" + std::to_string(samples) +
                                            ") to estimate the delay: give delay_samples");
  }
  return order;
}

MeasurementAnalysis analyze_measurement(const codec::MeasurementInput& input,
                                        const std::vector<std::size_t>& order,
                                        const ExecutedJob& job) {
  const double ts = job.sample_time_s;
  const std::size_t axes = job.axes.size();
  std::vector<Eigen::VectorXd> commands(axes), predicted(axes);
  for (std::size_t a = 0; a < axes; ++a) {
    const codec::MeasuredAxis& measured = input.axes[order[a]];
    commands[a] = measured.command ? *measured.command : job.axes[a].command;
    predicted[a] = predict_measurement(job.axes[a].plant, commands[a], ts, measured.quantity);
  }
  // One delay for the whole measurement (one acquisition chain): from the first position axis.
  std::size_t reference = 0;
  for (std::size_t a = 0; a < axes; ++a) {
    if (input.axes[order[a]].quantity == MeasuredQuantity::kPosition) {
      reference = a;
      break;
    }
  }
  const Eigen::VectorXd& reference_output = input.axes[order[reference]].output;
  DelayEstimate delay;
  const bool estimated = !input.delay_samples;
  const long max_delay = std::min(200L, static_cast<long>(reference_output.size()) / 4);
  // A model error looks like a delay to the cross-correlation alone; refine_modal_model checks
  // the correlation's delay by the fit and keeps it only where the fit needs it. So with a
  // modal reference axis to refine, its refinement decides the one delay of the measurement.
  std::optional<ModelRefinement> reference_refinement;
  long correlated_delay = 0;
  const auto* reference_modal = std::get_if<ModalModel>(&job.axes[reference].plant);
  if (estimated && input.update_plants && reference_modal) {
    const codec::MeasuredAxis& measured = input.axes[order[reference]];
    reference_refinement = refine_modal_model(
        *reference_modal, commands[reference], measured.output, ts,
        {.quantity = measured.quantity, .keep_dc_gain = true, .max_delay_samples = max_delay});
    delay = reference_refinement->delay;
    correlated_delay = reference_refinement->correlated_delay_samples;
  } else if (estimated) {
    delay = estimate_delay(predicted[reference], reference_output, max_delay);
    correlated_delay = delay.samples;
  } else {
    delay.samples = *input.delay_samples;
    delay.correlation =
        increment_correlation(predicted[reference], reference_output, delay.samples);
  }

  MeasurementAnalysis analysis;
  json record_axes = json::array();
  for (std::size_t a = 0; a < axes; ++a) {
    const ExecutedJob::Axis& axis = job.axes[a];
    const codec::MeasuredAxis& measured = input.axes[order[a]];
    json out = {{"name", axis.name},
                {"quantity", to_string(measured.quantity)},
                {"command_source", measured.command ? "measurement" : "job"},
                {"predicted", {{"rms_error", rms(axis.desired - axis.predicted)}}}};
    PlantModel model_for_error = axis.plant;
    const ModalModel* modal = std::get_if<ModalModel>(&axis.plant);
    if (!input.update_plants) {
      out["model_update"] = {{"status", "skipped"}, {"message", "update_plants is false"}};
    } else if (!modal) {
      out["model_update"] = {
          {"status", "skipped"},
          {"message", "model refinement needs a modal plant (C1 model.type \"modal\")"}};
    } else {
      const ModelRefinement refinement =
          a == reference && reference_refinement
              ? *reference_refinement
              : refine_modal_model(*modal, commands[a], measured.output, ts,
                                   {.quantity = measured.quantity,
                                    .keep_dc_gain = true,
                                    .delay_samples = delay.samples});
      const bool better = refinement.after.rms < refinement.before.rms;
      json update = {{"status", better ? "refined" : "kept"},
                     {"model", codec::plant_model_to_json(PlantModel(refinement.model))},
                     {"prediction_error_before", prediction_error_json(refinement.before)},
                     {"prediction_error_after", prediction_error_json(refinement.after)},
                     {"iterations", refinement.iterations},
                     {"converged", refinement.converged},
                     {"samples_used", refinement.samples_used},
                     {"noise_rms", refinement.noise_rms}};
      if (!refinement.message.empty()) update["message"] = refinement.message;
      out["model_update"] = std::move(update);
      if (better) {
        model_for_error = refinement.model;
        analysis.improved.push_back({.axis = a, .model = refinement.model});
      }
    }
    if (measured.quantity == MeasuredQuantity::kPosition) {
      const Eigen::VectorXd prediction =
          predict_measurement(model_for_error, commands[a], ts, MeasuredQuantity::kPosition);
      const Eigen::VectorXd error =
          axis.desired - align_measurement(measured.output, prediction, delay.samples);
      out["measured"] = {{"rms_error", rms(error)}, {"max_error", max_abs(error)}};
    }
    out["output"] = std_vector(measured.output);
    if (measured.command) out["command"] = std_vector(*measured.command);
    record_axes.push_back(std::move(out));
  }
  json delay_json = {
      {"samples", delay.samples}, {"estimated", estimated}, {"correlation", delay.correlation}};
  if (estimated) delay_json["correlated_samples"] = correlated_delay;
  analysis.record = {{"sample_time_s", ts},
                     {"samples", job.axes.empty() ? 0 : job.axes.front().command.size()},
                     {"delay", delay_json},
                     {"update_plants", input.update_plants},
                     {"axes", std::move(record_axes)}};
  return analysis;
}

Eigen::VectorXd executed_command(const json& record_axis, const ExecutedJob::Axis& axis) {
  if (record_axis.contains("command")) return vector_of(record_axis.at("command"));
  return axis.command;
}

PlantModel model_after(const json& record_axis, const ExecutedJob::Axis& axis) {
  const json update = record_axis.value("model_update", json::object());
  if (update.value("status", "") == "refined" && update.contains("model")) {
    return codec::plant_model_from_json(update.at("model"));
  }
  return axis.plant;
}

json measurement_plot(const json& record, const ExecutedJob& job, std::size_t max_points) {
  const double ts = job.sample_time_s;
  const long delay = record.at("delay").at("samples").get<long>();
  PlotData plot;
  plot.series = "measurement";
  plot.x_name = "t";
  const auto samples = job.axes.empty() ? 0 : static_cast<std::size_t>(job.axes[0].command.size());
  for (std::size_t k = 0; k < samples; ++k) plot.x.push_back(static_cast<double>(k) * ts);
  static const char* kLines[] = {"desired", "predicted", "measured", "refined_predicted"};
  std::vector<std::string> quantities;
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const ExecutedJob::Axis& axis = job.axes[a];
    const json& record_axis = record.at("axes").at(a);
    const MeasuredQuantity quantity = quantity_of(record_axis);
    quantities.push_back(to_string(quantity));
    const Eigen::VectorXd command = executed_command(record_axis, axis);
    const Eigen::VectorXd refined =
        predict_measurement(model_after(record_axis, axis), command, ts, quantity);
    const Eigen::VectorXd measured =
        align_measurement(vector_of(record_axis.at("output")), refined, delay);
    // Curves in the measured quantity, so that they overlay.
    const bool position = quantity == MeasuredQuantity::kPosition;
    const Eigen::VectorXd desired = position ? axis.desired : acceleration_of(axis.desired, ts);
    const Eigen::VectorXd predicted =
        position ? axis.predicted : acceleration_of(axis.predicted, ts);
    for (const auto& [name, values] :
         {std::pair{kLines[0], &desired}, std::pair{kLines[1], &predicted},
          std::pair{kLines[2], &measured}, std::pair{kLines[3], &refined}}) {
      plot.lines.push_back({.name = name, .values = std_vector(*values)});
    }
  }
  plot.source_points = plot.x.size();
  decimate_min_max(plot, max_points);
  json axes = json::array();
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    json axis = {{"name", job.axes[a].name}, {"quantity", quantities[a]}};
    for (std::size_t l = 0; l < 4; ++l) axis[kLines[l]] = plot.lines[4 * a + l].values;
    axes.push_back(std::move(axis));
  }
  return {{"t", plot.x},
          {"axes", std::move(axes)},
          {"delay_samples", delay},
          {"source_points", plot.source_points},
          {"points", plot.x.size()},
          {"decimated", plot.decimated}};
}

AxisLearning learning_for_axis(const json& record, std::size_t a, const ExecutedJob& job,
                               const codec::LearnFromSpec& spec) {
  const ExecutedJob::Axis& axis = job.axes.at(a);
  const json& record_axis = record.at("axes").at(a);
  const double ts = job.sample_time_s;
  const long delay = record.at("delay").at("samples").get<long>();
  const Eigen::VectorXd command = executed_command(record_axis, axis);
  const PlantModel model = spec.update_model ? model_after(record_axis, axis) : axis.plant;
  const Eigen::VectorXd position =
      predict_measurement(model, command, ts, MeasuredQuantity::kPosition);
  AxisLearning learning;
  learning.step.previous_control_points = axis.control_points;
  learning.step.gain = spec.gain;
  learning.step.regularization = spec.regularization;
  if (quantity_of(record_axis) == MeasuredQuantity::kPosition) {
    const Eigen::VectorXd measured = vector_of(record_axis.at("output"));
    learning.step.tracking_error = axis.desired - align_measurement(measured, position, delay);
    // The noise alone (not what the model misses) decides how much of e_k is worth a step.
    learning.step.noise_rms =
        measurement_noise_rms(align_measurement(measured, position, delay) - position);
  } else {
    // No measured position: the error the (refined) model predicts for the executed command.
    learning.step.tracking_error = axis.desired - position;
    learning.message = "acceleration measurement: e_k is the desired minus the " +
                       std::string(spec.update_model ? "refined" : "job's") +
                       " model's predicted position (no measured position)";
  }
  return learning;
}

}  // namespace quell::service
