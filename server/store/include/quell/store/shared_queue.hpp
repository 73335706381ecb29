// The job queue shared by replicas of `quell serve` on one database (PostgresStore). A job is
// a row of `jobs` with a state: queued, running (leased by one replica until lease_until) or
// finished (its outcome written). Replicas claim queued rows with FOR UPDATE SKIP LOCKED, renew
// their leases while they run, and finish a job only while its lease is still theirs: a lease
// is (owner, claim number), so a job has exactly one result whatever dies when.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace quell::store {

/// A job this replica now holds the lease of.
struct ClaimedJob {
  nlohmann::json record;          ///< the stored job record (job_record.hpp)
  int claim = 0;                  ///< the lease's claim number (renew and finish name it)
  std::int64_t started_ms = 0;    ///< when it was claimed (Unix ms, database clock)
  bool cancel_requested = false;  ///< a cancel arrived while it was queued
};

/// One row's queue state, as any replica reads it.
struct QueueState {
  std::string id;
  std::string state;  ///< "queued", "running", else finished (the outcome says how)
  double progress = 0;
  bool cancel_requested = false;
  std::int64_t started_ms = 0;
  std::int64_t queue_position = 0;  ///< among queued jobs, oldest first (0 when not queued)
  bool finished() const { return state != "queued" && state != "running"; }
};

/// What renew found.
struct Renewal {
  bool ours = false;              ///< false: the lease expired and was taken; drop the run
  bool cancel_requested = false;  ///< a replica asked to cancel it
};

/// Checksums of what finish stored.
struct FinishedChecksums {
  std::string result;  ///< of the full result ("" without one)
  std::string served;  ///< of its served text ("" without one)
};

enum class CancelState { kNotFound, kQueued, kRunning, kFinished };

class SharedQueue {
 public:
  virtual ~SharedQueue() = default;

  /// Stores a new job as queued unless `capacity` jobs are queued already (returns false).
  virtual bool enqueue(const std::string& id, const nlohmann::json& record,
                       std::size_t capacity) const = 0;
  /// Leases the oldest queued job (or job `only_id`, if it is still queued) to `owner`.
  virtual std::optional<ClaimedJob> claim(const std::string& owner, std::chrono::milliseconds lease,
                                          const std::string& only_id = {}) const = 0;
  /// Extends the lease and writes the progress (0..1).
  virtual Renewal renew(const std::string& id, const std::string& owner, int claim,
                        std::chrono::milliseconds lease, double progress) const = 0;
  /// Queues again every running job whose lease has expired (its replica died); returns them.
  virtual std::vector<std::string> requeue_expired() const = 0;
  /// Queues again the jobs leased to `owner` (a replica that stops without finishing them).
  virtual void release(const std::string& owner) const = 0;
  /// Queues again finished jobs without an outcome (removed as damaged); returns them.
  virtual std::vector<std::string> requeue_orphans() const = 0;
  /// In one transaction, only while the lease (owner, claim) holds: the served result and the
  /// full result (when given), the outcome (Store::put_finished's form) and the state
  /// `status`. nullopt: the lease was lost, nothing was written.
  virtual std::optional<FinishedChecksums> finish(const std::string& id, const std::string& owner,
                                                  int claim,
                                                  const std::optional<std::string>& served_text,
                                                  const std::optional<std::string>& result_json,
                                                  const nlohmann::json& outcome,
                                                  const std::string& status) const = 0;
  /// Sets cancel_requested on a queued or running job; says which it was.
  virtual CancelState request_cancel(const std::string& id) const = 0;
  /// Every job's queue state (list), or one job's (nullopt: no such job).
  virtual std::vector<QueueState> states() const = 0;
  virtual std::optional<QueueState> state(const std::string& id) const = 0;
  /// The stored outcome of a finished job (Store::put_finished's form).
  virtual std::optional<nlohmann::json> load_outcome(const std::string& id) const = 0;
  /// One round trip: false when the database cannot be reached.
  virtual bool reachable() const = 0;
};

}  // namespace quell::store
