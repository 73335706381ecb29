// DDS types <-> the JSON contracts (C1 plants, C2 jobs, C3 results), so that DDS and REST go
// through one parser and one validator. Errors are quell::InvalidInput naming the IDL field
// ("axes[1].plant_id", "options_json.spline.degree").
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "quell.h"

namespace quell::dds {

/// PlantModel -> C1 plant object {"name", "model"}.
nlohmann::json plant_to_c1(const PlantModel& plant, const std::string& field);
/// C1 plant object -> PlantModel (modal tables typed, any other model as model_json).
PlantModel plant_from_c1(const nlohmann::json& plant, const std::string& plant_id);

/// CompensationRequest -> C2 job JSON (plant_id references kept for the job's resolver).
nlohmann::json request_to_c2(const CompensationRequest& request);
/// C2 job JSON -> CompensationRequest (what a controller sends).
CompensationRequest request_from_c2(const nlohmann::json& job, const std::string& request_id);

/// C3 result JSON (as GET /jobs/{id}/result returns it) -> CompensationResult.
CompensationResult result_from_c3(const nlohmann::json& result, const std::string& request_id);
/// CompensationResult -> C3 JSON (the fields the IDL carries).
nlohmann::json result_to_c3(const CompensationResult& result);

}  // namespace quell::dds
