// The default store: the service's files under --data. Layout (one JSON file per object,
// written atomically):
//   plants/<id>.json         plant record: {"id", "created_at", "name"?, "model"}
//   jobs/<id>.json           job record, written when a job is accepted (before the 202)
//   results/<id>.json        C3 result with all series (succeeded and solver-failed jobs)
//   results/<id>.c3.json     the same as GET /jobs/{id}/result serves it (streamed from here)
//   results/<id>.outcome.json  small summary; its presence marks the job as finished
//   plant_versions/<id>/<v>.json  version v >= 2 of plant <id> (version 1 is plants/<id>.json):
//                            {"id", "version", "created_at", "created_ms", "source", "model", ...}
//   measurements/<job_id>/<mid>.json  a C7 measurement of an executed job, with its series
#pragma once

#include <filesystem>

#include "quell/store/store.hpp"

namespace quell::store {

class FileStore final : public Store {
 public:
  /// Creates the directories when missing and removes temp files of interrupted writes.
  /// `sync` false skips fsync (see write_file_atomically).
  explicit FileStore(std::filesystem::path root, bool sync = true);

  const std::filesystem::path& root() const { return root_; }

  LoadedState load() const override;
  void put_plant(const std::string& id, const nlohmann::json& record) const override;
  void remove_plant(const std::string& id) const override;
  void put_plant_version(const std::string& id, int version,
                         const nlohmann::json& record) const override;
  void remove_plant_versions(const std::string& id) const override;
  void put_measurement(const std::string& job_id, const std::string& measurement_id,
                       const nlohmann::json& record) const override;
  std::optional<nlohmann::json> load_measurement(const std::string& job_id,
                                                 const std::string& measurement_id) const override;
  void put_job(const std::string& id, const nlohmann::json& record) const override;
  std::optional<nlohmann::json> load_job(const std::string& id) const override;
  std::string put_finished(const std::string& id, const std::optional<std::string>& result_json,
                           const nlohmann::json& outcome) const override;
  std::optional<std::string> load_result(const std::string& id,
                                         const std::string& expected_checksum) const override;
  std::string put_served_result(const std::string& id, const std::string& text) const override;
  /// The result's own file under results/ (read in 64 KB pieces to check, never whole).
  std::optional<std::filesystem::path> result_file(
      const std::string& id, bool served, const std::string& expected_checksum) const override;
  std::uint64_t finished_bytes(const std::string& id) const override;
  void remove_finished(const std::string& id) const override;

 private:
  std::filesystem::path file(const char* folder, const std::string& id, const char* suffix) const;
  /// root/<folder>/<owner>: the per-object folder of versions or measurements.
  std::filesystem::path folder_of(const char* folder, const std::string& owner) const;

  std::filesystem::path root_;
  bool sync_ = true;
};

}  // namespace quell::store
