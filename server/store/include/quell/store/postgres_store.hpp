// The store in a PostgreSQL database (`quell serve --store postgresql://...`), through libpq.
// Tables plants, plant_versions, jobs, outcomes, results, measurements (pg_schema.cpp); the
// service creates and migrates them itself. Each put_* is one transaction, committed (durable:
// synchronous_commit) before it returns; put_finished stores result and outcome together.
// Large bodies are deflated (compression.hpp); results keep the file store's checksums.
// Results to stream are materialised once into files under `cache_dir` (result_file).
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "quell/store/shared_queue.hpp"
#include "quell/store/store.hpp"

namespace quell::store {

namespace pg {
class Pool;
}

class PostgresStore final : public Store, public SharedQueue {
 public:
  /// Connects to `uri` and migrates the schema; empties `cache_dir` (this process's result
  /// files). Throws StorageError (unreachable() when the server cannot be reached).
  PostgresStore(const std::string& uri, std::filesystem::path cache_dir);
  ~PostgresStore() override;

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
  /// `cache_dir`/<id>.<full|served>.json, written from the database on the first call (and
  /// again on every call with a checksum, which checks the database's copy). A file because
  /// the HTTP layer streams files in 64 KB pieces: a result is in memory once, while it is
  /// copied out, never per request.
  std::optional<std::filesystem::path> result_file(
      const std::string& id, bool served, const std::string& expected_checksum) const override;
  std::uint64_t finished_bytes(const std::string& id) const override;
  void remove_finished(const std::string& id) const override;

  // The shared queue (postgres_queue.cpp).
  const SharedQueue* shared_queue() const override { return this; }
  bool enqueue(const std::string& id, const nlohmann::json& record,
               std::size_t capacity) const override;
  std::optional<ClaimedJob> claim(const std::string& owner, std::chrono::milliseconds lease,
                                  const std::string& only_id) const override;
  Renewal renew(const std::string& id, const std::string& owner, int claim,
                std::chrono::milliseconds lease, double progress) const override;
  std::vector<std::string> requeue_expired() const override;
  void release(const std::string& owner) const override;
  std::vector<std::string> requeue_orphans() const override;
  std::optional<FinishedChecksums> finish(const std::string& id, const std::string& owner,
                                          int claim, const std::optional<std::string>& served_text,
                                          const std::optional<std::string>& result_json,
                                          const nlohmann::json& outcome,
                                          const std::string& status) const override;
  CancelState request_cancel(const std::string& id) const override;
  std::vector<QueueState> states() const override;
  std::optional<QueueState> state(const std::string& id) const override;
  std::optional<nlohmann::json> load_outcome(const std::string& id) const override;
  bool reachable() const override;

 private:
  /// The stored text of results row (id, kind), checked against `expected_checksum` when one is
  /// given (a mismatch removes the outcome and throws DamagedFile).
  std::optional<std::string> read_result(const std::string& id, const char* kind,
                                         const std::string& expected_checksum) const;
  std::filesystem::path cache_file(const std::string& id, bool served) const;

  std::unique_ptr<pg::Pool> pool_;
  std::filesystem::path cache_dir_;
};

}  // namespace quell::store
