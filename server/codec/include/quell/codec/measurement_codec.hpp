// C7 (measurement of an executed job) and C2 "learn_from": JSON and CSV readers.
//
// These readers check only what the request itself can say (types, finite samples, ranges);
// whether a measurement fits its job (axis names, lengths, sample time) is the service's
// check, since only it knows the job. Errors are quell::InvalidInput naming the field.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "quell/learning.hpp"

namespace quell::codec {

struct MeasuredAxis {
  std::string name;
  MeasuredQuantity quantity = MeasuredQuantity::kPosition;
  Eigen::VectorXd output;                  ///< measured samples, indexed like the command
  std::optional<Eigen::VectorXd> command;  ///< the executed command when it was not the job's
};

struct MeasurementInput {
  double sample_time_s = 0;           ///< s
  std::optional<std::string> job_id;  ///< when given, must be the job of the URL
  std::optional<long> delay_samples;  ///< known delay, >= 0; estimated when empty
  bool update_plants = true;          ///< refine modal plants from the run
  std::vector<MeasuredAxis> axes;
};

/// "position" / "acceleration"; nullopt for anything else.
std::optional<MeasuredQuantity> measured_quantity_from_string(std::string_view name);

/// C7 JSON. Field paths: "sample_time_s", "axes[1].output[17]", "axes[0].quantity", ...
MeasurementInput measurement_from_json(const nlohmann::json& body);

/// C7 as CSV text: a header row, then one row per sample. Columns: "t" (s, uniform: gives
/// the sample time), "<axis>" or "<axis>.output", optional "<axis>.command". `query` gives
/// sample_time_s (needed without a t column; must agree with it otherwise), quantity (all
/// axes), delay_samples, update_plants, job_id. Sample errors name the JSON path of the same
/// value ("axes[0].output[17]"), so CSV and JSON bodies are refused alike; malformed rows
/// name the line ("line 7").
MeasurementInput measurement_from_csv(std::string_view text,
                                      const std::map<std::string, std::string>& query);

/// C2 "learn_from": iterate on an executed job from one of its measurements.
struct LearnFromSpec {
  std::string job_id;                      ///< the source job
  std::optional<std::string> measurement;  ///< its measurement id; newest when empty
  std::optional<double> gain;              ///< L in (0, 1]; chosen from the noise when empty
  std::optional<double> regularization;    ///< lambda >= 0; core's default when empty
  bool update_model = true;                ///< use the measurement's refined plant
};

/// Field paths are relative to the learn_from object ("gain"); callers prefix "learn_from".
LearnFromSpec learn_from_from_json(const nlohmann::json& learn_from);
nlohmann::json learn_from_to_json(const LearnFromSpec& spec);

/// LearningReport -> {"gain", "regularization", "noise_rms", "error_rms", "step_rms",
/// "projected_rms"} (C3 axes[i].learning).
nlohmann::json learning_report_to_json(const LearningReport& report);

}  // namespace quell::codec
