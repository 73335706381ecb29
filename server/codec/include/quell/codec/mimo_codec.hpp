// C1 plants of coupled axis groups (claim 11): "mimo_state_space" and "mimo_modal" models
// stored like any plant (POST /plants, referenced by a job's coupled[].plant_id), and the
// measured "frf_matrix" (an FRF per channel on one frequency grid) fitted to "mimo_modal".
//
// "frf_matrix": {"type": "frf_matrix", "frequency_hz": [..], "real": [[[H_00..], [H_01..]],
//                [[H_10..], [H_11..]]], "imag": same shape, "modes": M}: real[i][j][k] is
//                Re H_ij(j 2 pi f_k), input j to output i; square (one input and output per
//                axis of the group). Field paths of errors are relative to the model object.
#pragma once

#include <nlohmann/json.hpp>

#include "quell/codec/json_codec.hpp"
#include "quell/identify_mimo.hpp"
#include "quell/mimo.hpp"

namespace quell::codec {

/// True for a model object of type "mimo_state_space" or "mimo_modal".
bool is_mimo_model(const nlohmann::json& model);

/// A MIMO "model" object -> MimoPlantModel, checked by quell::validate with one axis per input
/// (square: as many outputs). Paths relative to the model ("b", "modes[1].input_shape").
MimoPlantModel mimo_plant_model_from_json(const nlohmann::json& model);

/// MimoPlantModel -> its C1 "model" object (mimo_plant_model_from_json gives it back).
nlohmann::json mimo_plant_model_to_json(const MimoPlantModel& model);

/// A C1 plant object {"name"?, "model": MIMO} -> PlantRecord with `mimo` set (paths relative
/// to the plant: "model.c").
PlantRecord mimo_plant_from_json(const nlohmann::json& plant);

/// Inputs (= outputs = axes of the group) of a MIMO model.
int mimo_axes(const MimoPlantModel& model);

/// True for a model object of type "frf_matrix".
bool is_frf_matrix_model(const nlohmann::json& model);

struct FrfMatrixInput {
  FrfMatrixData measurement;
  MimoFitOptions options;
};

/// Reads a "frf_matrix" model object (JSON types and sizes; quell::validate not yet applied).
/// At most kMaxFrfPoints values over all channels.
FrfMatrixInput read_frf_matrix(const nlohmann::json& model);

/// {"method": "stacked_vector_fitting", "relative_rms_error", "points", "channels",
/// "iterations", "converged", "per_channel": [{"output", "input", "relative_rms_error"}],
/// "per_mode": [{"frequency_hz", "damping_ratio", "rank_one_residual"}]}.
nlohmann::json mimo_fit_quality_to_json(const MimoModalFit& fit);

/// What quell identify prints for an FRF matrix: {"name"?, "model": mimo_modal, "fit"}.
nlohmann::json identified_mimo_plant_to_json(const std::string& name, const MimoModalFit& fit);

}  // namespace quell::codec
