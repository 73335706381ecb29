// Readers for the optional sections of a C2 job (everything but sample_time_s and axes).
#pragma once

#include <array>

#include "json_node.hpp"
#include "quell/bspline.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/job.hpp"

namespace quell::codec::detail {

/// C2 "spline": degree and at most one of control_points, knot_spacing_samples, knots.
SplineSpec read_spline(const JsonNode& spline);

/// C2 "limits": {command, output: {velocity, acceleration, jerk}}, null meaning none.
Limits read_limits(const JsonNode& limits);

/// C2 "initial_conditions": {derivatives: k}, k = -1 for none.
/// C2 "objective": {"norm": 2 | "inf", "max_error_weight": w}.
Objective read_objective(const JsonNode& objective);

int read_initial_conditions(const JsonNode& initial_conditions);

/// C2 "tracking_weights": {velocity, acceleration, jerk}, each >= 0.
std::array<double, 3> read_tracking_weights(const JsonNode& weights);

/// C2 "lookahead": {mode: "full"} or {mode: "limited", window_samples, commit_samples}.
Lookahead read_lookahead(const JsonNode& lookahead);

/// C2 "plant" or "plant_id" (with "plant_version") of an axis object, resolved and validated.
PlantModel read_axis_plant(const JsonNode& axis, const VersionedPlantResolver& resolve);

/// The optional sections of a C2 job, spline .. compare, into `job` (defaults kept).
void read_job_options(const JsonNode& root, CompensationJob& job);

/// Size checks that need the whole job (settle hold, knot spacing).
void check_problem_size(const JsonNode& root, const CompensationJob& job);

}  // namespace quell::codec::detail
