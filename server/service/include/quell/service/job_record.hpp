// What a stored job record (store::Store::put_job) holds beyond the C2 body, and how it is
// read back: the plant versions the job used, its learning steps (C2 "learn_from", expanded by
// the service), and the annotations its views and result carry (series, plants, learn_from).
//
// Record: {"id", "created_ms", "created_at",
//          "job": C2 body (learn_from jobs: the expanded job; plant_version pinned per axis),
//          "plants": {"<id>": C1} (newest version used; kept for records of older builds),
//          "plant_versions"?: {"<id>": {"<v>": C1}},
//          "learning"?: [LearningStep JSON or null per axis],
//          "annotations"?: see annotate_view,
//          "owner"?: the submitting tenant (access.hpp); absent: admin's only}
#pragma once

#include <nlohmann/json.hpp>

#include <memory>

#include "quell/codec/toolpath_codec.hpp"
#include "quell/job.hpp"

namespace quell::service {

/// The CompensationJob of a stored record, validated (throws InvalidInput / std::exception
/// when the record no longer decodes).
CompensationJob job_from_record(const nlohmann::json& record);

/// The read and planned toolpath of a stored toolpath job's record, null for other jobs.
std::shared_ptr<const codec::ToolpathJob> toolpath_from_record(const nlohmann::json& record);

nlohmann::json learning_step_to_json(const LearningStep& step);
LearningStep learning_step_from_json(const nlohmann::json& step);

/// Annotations: {"series_id", "iteration", "learn_from"?, "axes": [{"plant"?: {"id",
/// "version"}, "learning"?: {"source_job", "measurement", "message"?}}]}. Adds series_id,
/// iteration, learn_from and axes[i].plant to a job view (GET /jobs/{id}, the outcome).
void annotate_view(nlohmann::json& view, const nlohmann::json& annotations);

/// GET /jobs/{id}/result's body: `result` (stored with every series) without axes[i].desired
/// and axes[i].uncompensated_output, dumped member by member (no trimmed copy of a large
/// result is made); the same text as dumping the trimmed copy.
std::string served_result_text(const nlohmann::json& result);

/// Adds series_id, learn_from, axes[i].plant and the learning source (merged into the
/// result's axes[i].learning from core) to a C3 result.
void annotate_result(nlohmann::json& result, const nlohmann::json& annotations);

}  // namespace quell::service
