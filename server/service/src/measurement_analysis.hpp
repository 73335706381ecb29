// The numerics behind C7 measurements and learn_from, kept out of the route files: checking a
// measurement against its job, delay, measured tracking error, model refinement, the plot
// overlay, and the learning step of the next iteration. Uses core's learning.hpp.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "quell/codec/measurement_codec.hpp"
#include "quell/job.hpp"
#include "quell/service/service_config.hpp"

namespace quell::service {

/// What a measurement is checked against and compared with: one executed (succeeded) job.
struct ExecutedJob {
  struct Axis {
    std::string name;
    Eigen::VectorXd desired;    ///< with the settle hold
    Eigen::VectorXd command;    ///< the job's command x_dm*
    Eigen::VectorXd predicted;  ///< the job's predicted output
    Eigen::VectorXd control_points;
    PlantModel plant;                     ///< the model the job was solved with
    std::optional<std::string> plant_id;  ///< when it was a stored plant
    int plant_version = 0;                ///< its version then
  };
  std::string id;
  double sample_time_s = 0;
  std::vector<Axis> axes;
};

/// From the stored record (job_record.hpp) and the C3 result with all series.
ExecutedJob executed_job(const std::string& id, const nlohmann::json& record,
                         const nlohmann::json& result);

/// Checks `input` against the job (InvalidInput naming the field; nothing computed yet) and
/// returns, per job axis, the index of its axis in `input`.
std::vector<std::size_t> match_measurement(const codec::MeasurementInput& input,
                                           const ExecutedJob& job, const ServiceLimits& limits);

/// One axis whose refined model may become a new plant version.
struct RefinedPlant {
  std::size_t axis = 0;
  ModalModel model;
};

struct MeasurementAnalysis {
  /// The record without id, job_id, created_at and without model_update.plant_id/version
  /// (the caller stores versions first): sample_time_s, samples, delay, axes[...].
  nlohmann::json record;
  std::vector<RefinedPlant> improved;  ///< refined models better than the job's (after < before)
};

/// Delay, tracking errors and (when asked) the model refinement of every axis. CPU-heavy
/// (the fit: ~0.1-0.5 s per axis at 10^4 samples).
MeasurementAnalysis analyze_measurement(const codec::MeasurementInput& input,
                                        const std::vector<std::size_t>& order,
                                        const ExecutedJob& job);

/// The executed command of job axis `a` for a stored record: its "command" series when the
/// measurement gave one, the job's otherwise.
Eigen::VectorXd executed_command(const nlohmann::json& record_axis, const ExecutedJob::Axis& axis);

/// The model a record's axis predicts with after the measurement: the refined one when the
/// record has it, the job's otherwise.
PlantModel model_after(const nlohmann::json& record_axis, const ExecutedJob::Axis& axis);

/// GET .../measurements/{mid}/plot: {"t", "axes": [{"name", "quantity", "desired",
/// "predicted", "measured", "refined_predicted"}], ...}, min/max decimated to max_points.
nlohmann::json measurement_plot(const nlohmann::json& record, const ExecutedJob& job,
                                std::size_t max_points);

/// The learning step of job axis `a` from a stored measurement record (with series), and the
/// message to report (acceleration measurements have no measured position).
struct AxisLearning {
  LearningStep step;
  std::string message;
};
AxisLearning learning_for_axis(const nlohmann::json& record, std::size_t a, const ExecutedJob& job,
                               const codec::LearnFromSpec& spec);

}  // namespace quell::service
