// The settings of a stream (DDS TrajectorySegment.options_json) -> core's StreamSettings.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "quell/streaming.hpp"

namespace quell::codec {

/// Reads the C2-style stream settings: "spline" {degree, knot_spacing_samples (whole samples)},
/// "lookahead" {mode: "limited", window_samples, commit_samples}, "limits",
/// "initial_conditions". Absent sections keep StreamSettings' defaults. Errors are
/// InvalidInput with paths under `root` ("options_json.spline.degree").
StreamSettings stream_settings_from_json(const nlohmann::json& options, double sample_time_s,
                                         const std::string& root);

/// The stream's "learning" section: {"online": bool, "refit_samples"?: N, "delay_samples"?: D}.
struct StreamLearning {
  bool online = false;                ///< refine the axes' models from measurements
  long refit_samples = 0;             ///< new measured samples between fits; 0: 1 s worth
  std::optional<long> delay_samples;  ///< known measurement delay; estimated when absent
};

/// Reads options["learning"] (absent: off). Errors as above ("options_json.learning.online").
StreamLearning stream_learning_from_json(const nlohmann::json& options, const std::string& root);

}  // namespace quell::codec
