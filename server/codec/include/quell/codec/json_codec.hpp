// JSON <-> core types for the contracts C1 (plant model), C2 (job) and C3 (result).
//
// Every error is a quell::InvalidInput whose field() is the JSON path of the offending value
// ("axes[1].desired[17]", "spline.degree"); problem() says what is wrong with it.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "quell/job.hpp"
#include "quell/mimo.hpp"
#include "quell/plant.hpp"

namespace quell::codec {

/// Finds a stored plant for C2 "plant_id"; nullopt when there is none with that id.
using PlantResolver = std::function<std::optional<PlantModel>(const std::string& id)>;

/// A resolver that knows no plant (the CLI has no plant store).
PlantResolver no_stored_plants();

/// C2 "plant_id" with its optional "plant_version" (>= 1; the newest when absent).
struct PlantReference {
  std::string id;
  std::optional<int> version;
};

/// Finds a stored plant by id and version (the REST service's store keeps versions);
/// nullopt when there is none.
using VersionedPlantResolver = std::function<std::optional<PlantModel>(const PlantReference&)>;

/// Finds a stored MIMO plant for C2 "coupled[].plant_id" (+ "plant_version"); nullopt when
/// there is none. May throw InvalidInput (field "") for an id that is not a MIMO plant: the
/// codec reports it at the plant_id's path.
using MimoPlantResolver = std::function<std::optional<MimoPlantModel>(const PlantReference&)>;

/// Parses JSON text. Syntax errors, number overflow ("1e400") and duplicate keys in an object
/// become InvalidInput (field "" or the duplicated key's path) with line and column.
nlohmann::json parse_json(std::string_view text);

/// C1 "model" object -> PlantModel, checked by quell::validate(PlantModel). Field paths are
/// relative to the model object ("type", "modes[2].damping_ratio").
PlantModel plant_model_from_json(const nlohmann::json& model);

/// PlantModel -> C1 "model" object, such that plant_model_from_json gives the same model back.
nlohmann::json plant_model_to_json(const PlantModel& model);

/// A C1 plant object: {"name": ..., "model": {...}}.
struct PlantRecord {
  std::string name;  ///< optional in JSON; empty when not given
  PlantModel model;  ///< unused when `mimo` is set
  /// A coupled group's plant (mimo_codec.hpp: mimo_plant_from_json); plant_from_json never
  /// sets it (an axis plant is single-input single-output).
  std::optional<MimoPlantModel> mimo;
};

/// C1 plant object -> PlantRecord. Field paths relative to the plant ("model.modes[0].alpha").
PlantRecord plant_from_json(const nlohmann::json& plant);

/// PlantRecord -> C1 plant object ("name" left out when empty; a MIMO model when `mimo`).
nlohmann::json plant_to_json(const PlantRecord& plant);

/// C2 job -> CompensationJob, fully validated (quell::validate(CompensationJob) included), with
/// the defaults of C2 for what the job leaves out. Field paths are C2 paths.
CompensationJob job_from_json(const nlohmann::json& job, const PlantResolver& resolve);

/// job_from_json without core's quell::validate(CompensationJob): JSON types, required fields,
/// enums, sizes and the codec's own range checks only. For tests of the codec, and for front
/// ends that accept what a later core build may support (limits, limited look-ahead).
CompensationJob read_job(const nlohmann::json& job, const PlantResolver& resolve);

/// The same with plant versions. A plain PlantResolver above refuses "plant_version" (a front
/// without a versioned store cannot honour it). C2 "learn_from" is not read here (refused as
/// an unknown field): the REST service expands it into a full job first.
CompensationJob job_from_json(const nlohmann::json& job, const VersionedPlantResolver& resolve);
CompensationJob read_job(const nlohmann::json& job, const VersionedPlantResolver& resolve);

/// The same with stored MIMO plants for coupled[].plant_id (without: every such id is unknown).
CompensationJob job_from_json(const nlohmann::json& job, const VersionedPlantResolver& resolve,
                              const MimoPlantResolver& resolve_mimo);
CompensationJob read_job(const nlohmann::json& job, const VersionedPlantResolver& resolve,
                         const MimoPlantResolver& resolve_mimo);

/// What result_to_json adds beyond C3 (large series, off by default).
struct ResultJsonOptions {
  bool include_desired = false;               ///< axes[].desired, with the settle hold
  bool include_uncompensated_output = false;  ///< axes[].uncompensated_output
};

/// CompensationResult -> C3. Extensions beyond C3: axes[].metrics.uncompensated_command_peak,
/// axes[].non_minimum_phase_zeros ([re, im] pairs), solver.message, solver.condition_estimate,
/// and for a failed job error {code, message} (code = solver status).
nlohmann::json result_to_json(const CompensationResult& result, const std::string& job_id,
                              const ResultJsonOptions& options = {});

/// The same as compact JSON text, written directly: the sample series (most of the bytes) go
/// through std::to_chars instead of a JSON tree. Parses to a value equal to result_to_json's.
std::string result_to_json_text(const CompensationResult& result, const std::string& job_id,
                                const ResultJsonOptions& options = {});

}  // namespace quell::codec
