// The bounded job queue, the worker pool and the registry of every job's state.
//
// A job is written to disk (store::Store::put_job) before it is acknowledged, runs on a worker
// thread (never on an I/O thread), and its result and outcome are written before its status
// says finished. Jobs still queued or running when the process stops are re-queued by
// restore() on the next start.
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
#include "quell/store/store.hpp"

namespace quell::service {

struct JobManagerOptions {
  int workers = 1;                       ///< solver threads; 0 runs nothing (jobs stay queued)
  std::size_t queue_capacity = 64;       ///< queued jobs before submit() refuses
  std::size_t result_cache_entries = 8;  ///< parsed results kept for plots and downloads
  Retention retention;                   ///< finished jobs kept (service_config.hpp)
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

  mutable std::mutex mutex_;
  std::condition_variable work_ready_;
  std::condition_variable became_idle_;
  std::map<std::string, std::shared_ptr<Entry>> entries_;
  std::deque<std::shared_ptr<Entry>> queue_;
  std::size_t reserved_ = 0;  ///< slots taken by submits that are writing their record
  int running_ = 0;
  bool accepting_ = true;
  bool stopping_ = false;
  std::atomic<bool> abandon_{false};  ///< set past the shutdown grace period
  double mean_solve_s_ = 0.05;        ///< for Retry-After; updated as jobs finish
  std::uint64_t sequence_ = 0;        ///< orders jobs created in the same millisecond
  std::vector<std::thread> workers_;

  mutable std::mutex listeners_mutex_;
  std::vector<FinishListener> listeners_;
  std::vector<RemoveListener> remove_listeners_;
  std::atomic<std::uint64_t> evicted_{0};  ///< finished jobs deleted by retention

  mutable std::mutex cache_mutex_;
  mutable std::list<std::pair<std::string, std::shared_ptr<const nlohmann::json>>> cache_;
};

}  // namespace quell::service
