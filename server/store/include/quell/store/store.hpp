// The service's files under --data. Layout (one JSON file per object, written atomically):
//   plants/<id>.json         plant record: {"id", "created_at", "name"?, "model"}
//   jobs/<id>.json           job record, written when a job is accepted (before the 202)
//   results/<id>.json        C3 result with all series (succeeded and solver-failed jobs)
//   results/<id>.c3.json     the same as GET /jobs/{id}/result serves it (streamed from here)
//   results/<id>.outcome.json  small summary; its presence marks the job as finished
//   plant_versions/<id>/<v>.json  version v >= 2 of plant <id> (version 1 is plants/<id>.json):
//                            {"id", "version", "created_at", "created_ms", "source", "model", ...}
//   measurements/<job_id>/<mid>.json  a C7 measurement of an executed job, with its series
// A job record without an outcome was queued or running when the process stopped: it is
// re-queued on start, never dropped.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace quell::store {

/// What Store::load found; unreadable files are reported, not fatal.
struct LoadedState {
  std::vector<nlohmann::json> plants;    ///< plant records, any order
  std::vector<nlohmann::json> outcomes;  ///< outcome summaries of finished jobs
  std::vector<nlohmann::json> pending;   ///< job records without an outcome
  /// plant_versions records of plants that exist, any order
  std::vector<nlohmann::json> plant_versions;
  /// measurement records with their series, any order
  std::vector<nlohmann::json> measurements;
  std::vector<std::string> warnings;  ///< "cannot parse jobs/x.json: ..."
  int damaged_outcomes = 0;           ///< finished jobs whose outcome did not parse: re-run
  int damaged_results = 0;            ///< finished jobs whose result was missing or truncated
};

/// A stored file that is there but not what was written (torn, flipped, truncated).
class DamagedFile : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Store {
 public:
  /// Creates the directories when missing and removes temp files of interrupted writes.
  /// `sync` false skips fsync (see write_file_atomically).
  explicit Store(std::filesystem::path root, bool sync = true);

  const std::filesystem::path& root() const { return root_; }

  /// Reads everything needed at start-up (outcomes, not full results).
  LoadedState load() const;

  void put_plant(const std::string& id, const nlohmann::json& record) const;
  /// Removes the plant with all its versions (plants/<id>.json first, so that a crash midway
  /// leaves no plant, only orphaned versions that load() ignores).
  void remove_plant(const std::string& id) const;
  /// Version `version` >= 2 of plant `id`, durable when this returns.
  void put_plant_version(const std::string& id, int version, const nlohmann::json& record) const;
  /// Only the versions >= 2 (plants/<id>.json itself is not touched).
  void remove_plant_versions(const std::string& id) const;

  /// A measurement record of job `job_id`, durable when this returns.
  void put_measurement(const std::string& job_id, const std::string& measurement_id,
                       const nlohmann::json& record) const;
  std::optional<nlohmann::json> load_measurement(const std::string& job_id,
                                                 const std::string& measurement_id) const;

  void put_job(const std::string& id, const nlohmann::json& record) const;
  std::optional<nlohmann::json> load_job(const std::string& id) const;

  /// Writes the result (if any) first, then the outcome, so an outcome never points at nothing.
  /// The stored outcome adds the result's size and checksum (result_bytes, result_checksum).
  /// Returns the checksum (empty without a result).
  std::string put_finished(const std::string& id, const std::optional<std::string>& result_json,
                           const nlohmann::json& outcome) const;
  /// The result text; with `expected_checksum` (the outcome's result_checksum) a result that
  /// does not match throws DamagedFile, and its outcome is removed so that the next start
  /// runs the job again.
  std::optional<std::string> load_result(const std::string& id,
                                         const std::string& expected_checksum = {}) const;

  /// The result as GET /jobs/{id}/result serves it (results/<id>.c3.json), written before
  /// put_finished so that the outcome never points at nothing; returns its checksum (the
  /// outcome keeps it as served_checksum).
  std::string put_served_result(const std::string& id, const std::string& text) const;
  /// The file of the stored result (`served`: the .c3.json one) to stream, once its content
  /// matched `expected_checksum` (read in 64 KB pieces, never whole; "" skips the check);
  /// nullopt when missing. A mismatch throws DamagedFile and removes the outcome, as
  /// load_result does.
  std::optional<std::filesystem::path> result_file(const std::string& id, bool served,
                                                   const std::string& expected_checksum) const;

  /// Bytes of a job's record, outcome and result on disk (0 for what is missing).
  std::uint64_t finished_bytes(const std::string& id) const;
  /// Deletes a finished job: its record first (so that a crash midway never re-runs it), then
  /// its outcome, result and measurements.
  void remove_finished(const std::string& id) const;

  /// True for ids that are safe as file names: [A-Za-z0-9_-], 1..64 characters.
  static bool is_safe_id(const std::string& id);

 private:
  std::filesystem::path file(const char* folder, const std::string& id, const char* suffix) const;
  /// root/<folder>/<owner>: the per-object folder of versions or measurements.
  std::filesystem::path folder_of(const char* folder, const std::string& owner) const;

  std::filesystem::path root_;
  bool sync_ = true;
};

}  // namespace quell::store
