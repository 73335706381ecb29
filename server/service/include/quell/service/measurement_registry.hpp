// Measurements of executed jobs (C7) in memory (summaries) and on disk (with their series).
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/store/store.hpp"

namespace quell::service {

class MeasurementRegistry {
 public:
  explicit MeasurementRegistry(const store::Store& store) : store_(store) {}

  /// The records found at start-up (store::LoadedState::measurements), series dropped.
  void restore(const std::vector<nlohmann::json>& records, std::vector<std::string>& warnings);

  /// Stores the full record (with axes[i].output / command) durably, then makes its summary
  /// visible. `record` has "id", "job_id" and "created_ms".
  void add(const nlohmann::json& record);

  /// Summaries (no sample series) of a job's measurements, oldest first.
  std::vector<nlohmann::json> list(const std::string& job_id) const;
  /// The newest summary of a job, or nullopt when it has none.
  std::optional<nlohmann::json> newest(const std::string& job_id) const;
  /// The job a measurement id belongs to, or nullopt when no job has it.
  std::optional<std::string> job_of(const std::string& measurement_id) const;
  /// The full stored record with its series, or nullopt.
  std::optional<nlohmann::json> load(const std::string& job_id,
                                     const std::string& measurement_id) const;

  /// A record without its series ("output", "command" of every axis; "created_ms").
  static nlohmann::json summary_of(const nlohmann::json& record);

  /// Forgets a deleted job's measurements (the store removed their files with the job).
  void remove_job(const std::string& job_id);

 private:
  void insert_locked(nlohmann::json summary);

  const store::Store& store_;
  mutable std::shared_mutex mutex_;
  std::map<std::string, std::vector<nlohmann::json>> by_job_;  ///< oldest first
  std::map<std::string, std::string> job_of_;                  ///< measurement id -> job id
};

}  // namespace quell::service
