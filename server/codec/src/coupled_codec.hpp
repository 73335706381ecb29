// C2 "coupled" (claim 11: axis groups with one MIMO plant) and its C3 result block.
#pragma once

#include <vector>

#include <nlohmann/json.hpp>

#include "json_node.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/job.hpp"

namespace quell::codec::detail {

/// Row-major nested arrays [[a00, a01], [a10, a11]] (plant_codec.cpp).
Eigen::MatrixXd read_matrix(const JsonNode& node);

/// The same back: row-major nested arrays (plant_codec.cpp).
nlohmann::json matrix_to_json(const Eigen::MatrixXd& matrix);

/// A "mimo_state_space" (a, b, c, d, sample_time_s) or "mimo_modal" (modes with input_shape,
/// output_shape, output_velocity_shape?, input_velocity_shape?) model object, not validated.
MimoPlantModel read_mimo_model(const JsonNode& model);

/// C2 "coupled": [{"axes": [names], "plant": {"name", "model": MIMO} | "plant_id" (+
/// "plant_version"): a stored MIMO plant found by `resolve`}]. Sizes and stability are
/// checked by quell::validate (paths "coupled[0].plant.model.b").
std::vector<CoupledGroup> read_coupled(const JsonNode& coupled, const MimoPlantResolver& resolve);

/// "coupled[g]" holding the axis `name`, or empty.
std::string coupled_group_path(const std::vector<CoupledGroup>& groups, const std::string& name);

/// C3 "coupled": per group its axes, per-axis FBS metrics and cross-coupling terms.
nlohmann::json coupled_to_json(const std::vector<CoupledGroupResult>& groups);

}  // namespace quell::codec::detail
