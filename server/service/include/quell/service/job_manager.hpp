// The bounded job queue, the worker pool and the registry of every job's state.
//
// A job is written to disk (store::Store::put_job) before it is acknowledged, runs on a worker
// thread (never on an I/O thread), and its result and outcome are written before its status
// says finished. Jobs still queued or running when the process stops are re-queued by
// restore() on the next start.
//
// With a store that has a shared queue (store::SharedQueue: PostgreSQL, replicas), the queue
// is the database's: submit() inserts a queued row, workers claim rows under leases that a
// keeper thread renews (writing progress, reading cancel requests) and re-queues when another
// replica's lease expired, finish() writes only while the lease holds. The entries here are
// then a cache of the database, refreshed by every read (any replica serves any job).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <list>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/codec/enums.hpp"
#include "quell/codec/toolpath_codec.hpp"
#include "quell/job.hpp"
#include "quell/service/access.hpp"
#include "quell/service/metrics.hpp"
#include "quell/service/service_config.hpp"
#include "quell/service/solver.hpp"
#include "quell/store/shared_queue.hpp"
#include "quell/store/store.hpp"

namespace quell::service {

struct JobManagerOptions {
  int workers = 1;                       ///< solver threads; 0 runs nothing (jobs stay queued)
  std::size_t queue_capacity = 64;       ///< queued jobs before submit() refuses
  std::size_t result_cache_entries = 8;  ///< parsed results kept for plots and downloads
  Retention retention;                   ///< finished jobs kept (service_config.hpp)
  /// With a shared queue (PostgreSQL): this replica's name in leases (lease_owner)
  std::string replica_id = "local";
  /// With a shared queue: how long a claimed job stays this replica's without a renewal
  /// (renewed every third of it; a dead replica's jobs are queued again after it)
  std::chrono::milliseconds lease{10'000};
};

/// What submit() did.
struct SubmitOutcome {
  enum class Kind { kAccepted, kQueueFull, kShuttingDown } kind = Kind::kAccepted;
  std::string id;         ///< when accepted
  nlohmann::json view;    ///< the job's status view when accepted
  int retry_after_s = 1;  ///< when refused
};

enum class CancelOutcome { kNotFound, kCancelled, kCancelling, kAlreadyFinished };
enum class RemoveOutcome { kNotFound, kNotFinished, kRemoved };

/// Told that a finished job was deleted (DELETE or retention), after its files are gone.
using RemoveListener = std::function<void(const std::string& id)>;

/// Told that a job finished (succeeded, failed or cancelled), on the thread that finished it,
/// once its outcome and result are readable through view() and result().
using FinishListener = std::function<void(const std::string& id, codec::JobStatus status)>;

class JobManager {
 public:
  JobManager(const store::Store& store, ServiceMetrics& metrics, JobManagerOptions options,
             SolveFunction solve = core_solver());
  /// Stops the workers without waiting for queued jobs (they stay on disk).
  ~JobManager();
  JobManager(const JobManager&) = delete;
  JobManager& operator=(const JobManager&) = delete;

  /// Loads finished jobs' outcomes and re-queues pending job records (in submission order);
  /// a record that no longer parses is marked failed with the reason. Call before start().
  void restore(const std::vector<nlohmann::json>& outcomes,
               const std::vector<nlohmann::json>& pending, std::vector<std::string>& warnings);

  void start();

  /// Queues a validated job. `body` is the C2 JSON as received and `plants` the stored plants
  /// it refers to ({"id": C1}), so that a restart can re-run it even if a plant is deleted.
  /// `extra` adds members to the stored record (job_record.hpp: plant_versions, learning,
  /// annotations, owner); annotations without a series make the job the root of its own series.
  /// `toolpath`: the read and planned toolpath of a C2 toolpath job (its result gets the
  /// "toolpath" section), null for other jobs.
  SubmitOutcome submit(const nlohmann::json& body, const nlohmann::json& plants,
                       CompensationJob job, nlohmann::json extra = nlohmann::json::object(),
                       std::shared_ptr<const codec::ToolpathJob> toolpath = nullptr);

  /// The stored job record (job_record.hpp), or nullopt for an unknown id.
  std::optional<nlohmann::json> record(const std::string& id) const;

  /// {"id", "status", "progress", "created_at", "axes": [{"name", "rms_error"...}], ...}.
  std::optional<nlohmann::json> view(const std::string& id) const;
  /// Newest first, at most `limit`, of the jobs `caller` sees (access.hpp).
  std::vector<nlohmann::json> list(std::size_t limit, const Caller& caller = {}) const;
  /// The tenant that submitted job `id` ("" for none), or nullopt for an unknown id.
  std::optional<std::string> owner(const std::string& id) const;
  /// Queued: cancelled now. Running: cancelled at core's next check, or when it returns (the
  /// result is then discarded). Finished: unchanged.
  CancelOutcome cancel(const std::string& id);

  /// A finished job: its record, outcome, result and measurements deleted from disk, then
  /// forgotten. Queued or running jobs are not removed (cancel them first).
  RemoveOutcome remove(const std::string& id);
  /// Deletes the oldest finished jobs beyond the retention limits; returns how many.
  std::size_t enforce_retention();
  void add_remove_listener(RemoveListener listener);
  /// Bytes of the finished jobs' records and results on disk.
  std::uint64_t stored_bytes() const;

  /// The C3 result with all series (desired and uncompensated output included), or nullptr
  /// when the job does not exist or has no result (queued, running, cancelled).
  std::shared_ptr<const nlohmann::json> result(const std::string& id) const;
  /// The stored result's file to stream, checked against its checksum (throws
  /// store::DamagedFile): all series, or as GET /result serves it (served_result_text).
  /// nullopt without a result, or for a job stored by an older build (no served file).
  std::optional<std::filesystem::path> result_file(const std::string& id, bool all_series) const;
  /// The job's status string, or nullopt for an unknown id.
  std::optional<codec::JobStatus> status(const std::string& id) const;

  JobGauges gauges() const;

  /// Whether the store answered its last round trip (the lease keeper's, with a shared
  /// queue; always true for files).
  bool store_reachable() const { return store_reachable_; }

  /// Adds a listener for every job that finishes from now on (the DDS front answers its
  /// requests this way). Listeners must be quick: they run on worker threads.
  void add_finish_listener(FinishListener listener);

  /// Stops accepting, lets running jobs finish for up to `grace`, then stops the workers.
  /// Returns false when a job was still running at the deadline (it will be re-queued on the
  /// next start, since its outcome was never written).
  bool drain(std::chrono::milliseconds grace);

 private:
  struct Entry;

  void worker_loop();
  // With a shared queue (see the top of this file).
  void shared_worker_loop();
  void keep_leases();
  /// The entry of a job this replica just claimed (its record decoded), or nullptr when the
  /// record does not decode (the job is then finished as failed).
  std::shared_ptr<Entry> adopt(const store::ClaimedJob& claimed);
  /// Brings entries_ up to date with the shared queue: one job, or all of them.
  void refresh(const std::string& id) const;
  void refresh_all() const;
  void sync(const store::QueueState& state) const;
  /// A new entry for a stored record (throws when it does not decode) or outcome.
  std::shared_ptr<Entry> entry_from_record(const nlohmann::json& record) const;
  std::shared_ptr<Entry> entry_from_outcome(const nlohmann::json& stored) const;
  /// Writes the finished job: to the shared queue under its lease (false: lost, discarded),
  /// else to the store. Sets the checksums; may turn `status` into failed (storage error).
  bool store_finished(const Entry& entry, codec::JobStatus& status, nlohmann::json& outcome,
                      nlohmann::json& stored, std::shared_ptr<const nlohmann::json>& result,
                      std::string& checksum, std::string& served_checksum);
  void run(const std::shared_ptr<Entry>& entry);
  void finish(const std::shared_ptr<Entry>& entry, codec::JobStatus status, nlohmann::json outcome,
              std::shared_ptr<const nlohmann::json> result);
  void notify_finished(const std::string& id, codec::JobStatus status) const;
  void enqueue_locked(std::shared_ptr<Entry> entry);
  nlohmann::json view_locked(const Entry& entry) const;
  int retry_after_locked() const;
  void cache_result(const std::string& id, std::shared_ptr<const nlohmann::json> result) const;
  /// A stored result failed its checksum: the job says so and has no result any more.
  void mark_damaged(const std::string& id, const store::DamagedFile& damaged) const;

  const store::Store& store_;
  ServiceMetrics& metrics_;
  const JobManagerOptions options_;
  const SolveFunction solve_;
  const store::SharedQueue* const shared_;  ///< nullptr: the queue is queue_ (files)

  mutable std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable became_idle_;
  /// Every job; with a shared queue a cache of the database that reads refresh (mutable).
  mutable std::map<std::string, std::shared_ptr<Entry>> entries_;
  std::deque<std::shared_ptr<Entry>> queue_;
  std::size_t reserved_ = 0;  ///< slots taken by submits that are writing their record
  int running_ = 0;
  bool accepting_ = true;
  bool stopping_ = false;
  std::atomic<bool> abandon_{false};    ///< set past the shutdown grace period
  double mean_solve_s_ = 0.05;          ///< for Retry-After; updated as jobs finish
  mutable std::uint64_t sequence_ = 0;  ///< orders jobs created in the same millisecond
  std::vector<std::thread> workers_;
  bool wake_ = false;  ///< a job was submitted here: a worker claims without waiting
  /// With a shared queue: jobs this replica runs under a lease, the keeper and its stop flag.
  std::vector<std::shared_ptr<Entry>> leased_;
  std::thread keeper_;
  bool keeper_stop_ = false;
  std::condition_variable keeper_wake_;
  std::atomic<bool> store_reachable_{true};

  mutable std::mutex listeners_mutex_;
  std::vector<FinishListener> listeners_;
  std::vector<RemoveListener> remove_listeners_;
  std::atomic<std::uint64_t> evicted_{0};  ///< finished jobs deleted by retention

  mutable std::mutex cache_mutex_;
  mutable std::list<std::pair<std::string, std::shared_ptr<const nlohmann::json>>> cache_;
};

}  // namespace quell::service
