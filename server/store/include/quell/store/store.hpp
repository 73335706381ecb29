// What the service keeps durably: plants (and their versions), accepted jobs, finished
// results with their outcomes, and measurements. Two backends implement it: FileStore (the
// default, one JSON file per object under --data, file_store.hpp) and PostgresStore
// (`--store postgresql://...`, postgres_store.hpp). Every put_* is durable when it returns.
// A job record without an outcome was queued or running when the process stopped: it is
// re-queued on start, never dropped.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/store/atomic_file.hpp"  // StorageError

namespace quell::store {

/// What Store::load found; unreadable objects are reported, not fatal.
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

class SharedQueue;  // shared_queue.hpp

/// A stored object that is there but not what was written (torn, flipped, truncated).
class DamagedFile : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The store's contract. Failures to write or reach the storage throw StorageError (its
/// unreachable() says the backend could not be reached at all: try again later).
class Store {
 public:
  virtual ~Store() = default;

  /// Reads everything needed at start-up (outcomes, not full results).
  virtual LoadedState load() const = 0;

  virtual void put_plant(const std::string& id, const nlohmann::json& record) const = 0;
  /// Removes the plant with all its versions (the plant first, so that a crash midway leaves
  /// no plant, only orphaned versions that load() ignores).
  virtual void remove_plant(const std::string& id) const = 0;
  /// Version `version` >= 2 of plant `id`, durable when this returns.
  virtual void put_plant_version(const std::string& id, int version,
                                 const nlohmann::json& record) const = 0;
  /// Only the versions >= 2 (the plant record itself is not touched).
  virtual void remove_plant_versions(const std::string& id) const = 0;

  /// A measurement record of job `job_id`, durable when this returns.
  virtual void put_measurement(const std::string& job_id, const std::string& measurement_id,
                               const nlohmann::json& record) const = 0;
  virtual std::optional<nlohmann::json> load_measurement(
      const std::string& job_id, const std::string& measurement_id) const = 0;

  virtual void put_job(const std::string& id, const nlohmann::json& record) const = 0;
  virtual std::optional<nlohmann::json> load_job(const std::string& id) const = 0;

  /// Writes the result (if any) first, then the outcome, so an outcome never points at nothing.
  /// The stored outcome adds the result's size and checksum (result_bytes, result_checksum).
  /// Returns the checksum (empty without a result).
  virtual std::string put_finished(const std::string& id,
                                   const std::optional<std::string>& result_json,
                                   const nlohmann::json& outcome) const = 0;
  /// The result text; with `expected_checksum` (the outcome's result_checksum) a result that
  /// does not match throws DamagedFile, and its outcome is removed so that the next start
  /// runs the job again.
  virtual std::optional<std::string> load_result(
      const std::string& id, const std::string& expected_checksum = {}) const = 0;

  /// The result as GET /jobs/{id}/result serves it, written before put_finished so that the
  /// outcome never points at nothing; returns its checksum (the outcome keeps it as
  /// served_checksum).
  virtual std::string put_served_result(const std::string& id, const std::string& text) const = 0;
  /// A file holding the stored result (`served`: the served text) for the HTTP layer to
  /// stream, once its content matched `expected_checksum` ("" skips the check); nullopt when
  /// missing. A mismatch throws DamagedFile and removes the outcome, as load_result does.
  /// A file, not a reader: the HTTP layer streams files in pieces already (never whole in
  /// memory), so both backends share that path; PostgresStore materialises a result once
  /// into a cache file of this process.
  virtual std::optional<std::filesystem::path> result_file(
      const std::string& id, bool served, const std::string& expected_checksum) const = 0;

  /// Bytes of a job's record, outcome and result as stored (0 for what is missing).
  virtual std::uint64_t finished_bytes(const std::string& id) const = 0;
  /// Deletes a finished job: its record first (so that a crash midway never re-runs it), then
  /// its outcome, result and measurements.
  virtual void remove_finished(const std::string& id) const = 0;

  /// The job queue shared with other replicas (PostgresStore), or nullptr: jobs are queued in
  /// this process's memory (FileStore).
  virtual const SharedQueue* shared_queue() const { return nullptr; }

  /// True for ids that are safe as file names: [A-Za-z0-9_-], 1..64 characters.
  static bool is_safe_id(const std::string& id);
};

/// The store `uri` names: "" is the FileStore under `data_dir`; "postgresql://..."
/// (or "postgres://...") a PostgresStore, whose result cache lives under `data_dir`. `sync`
/// false skips fsync of files (see write_file_atomically). Throws StorageError when the
/// database cannot be reached or migrated, std::invalid_argument for an unknown scheme.
std::unique_ptr<Store> open_store(const std::string& uri, const std::filesystem::path& data_dir,
                                  bool sync = true);

}  // namespace quell::store
