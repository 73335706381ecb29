#include "quell/service/job_manager.hpp"

#include <algorithm>
#include <cmath>

#include "quell/codec/json_codec.hpp"
#include "quell/service/clock.hpp"
#include "quell/service/job_record.hpp"
#include "quell/service/log.hpp"
#include "quell/store/atomic_file.hpp"

namespace quell::service {

using codec::JobStatus;
using nlohmann::json;

struct JobManager::Entry {
  std::string id;
  std::int64_t created_ms = 0;
  std::uint64_t sequence = 0;
  std::vector<std::string> axis_names;
  JobStatus status = JobStatus::kQueued;
  std::atomic<double> progress{0};
  std::atomic<bool> cancel_requested{false};
  std::shared_ptr<const CompensationJob> job;  ///< while queued or running
  std::int64_t started_ms = 0;
  json outcome;                    ///< the finished job's view (also on disk)
  bool has_result = false;         ///< a C3 result exists (succeeded, or failed by the solver)
  std::string result_checksum;     ///< of the stored result, checked when it is read
  std::string served_checksum;     ///< of its served form (.c3.json); "" in older stores
  bool files_verified = false;     ///< result and served files matched their checksums
  std::uint64_t stored_bytes = 0;  ///< its record and result on disk, once finished
  std::int64_t finished_ms = 0;
  json annotations;   ///< job_record.hpp: series, plants, learn_from (null: none)
  std::string owner;  ///< the tenant that submitted it (access.hpp); "": admin's only
  std::shared_ptr<const codec::ToolpathJob> toolpath;  ///< a toolpath job's plan, until it ran
  // With a shared queue:
  int claim = 0;                        ///< the lease's claim number, while this replica runs it
  std::atomic<bool> lease_lost{false};  ///< another replica took it: its result is discarded
  std::int64_t queue_position = 0;      ///< among the database's queued jobs
};

namespace {

bool is_finished(JobStatus status) {
  return status == JobStatus::kSucceeded || status == JobStatus::kFailed ||
         status == JobStatus::kCancelled;
}

std::string status_name(JobStatus status) {
  return std::string(codec::enum_to_string(status));
}

json axes_names_json(const std::vector<std::string>& names) {
  json axes = json::array();
  for (const std::string& name : names) axes.push_back({{"name", name}});
  return axes;
}

// The per-axis and contour figures the job list shows once a job has finished.
json summary_axes(const CompensationResult& result) {
  json axes = json::array();
  for (const AxisResult& axis : result.axes) {
    axes.push_back({{"name", axis.name},
                    {"rms_error", axis.metrics.rms_error},
                    {"max_error", axis.metrics.max_error},
                    {"uncompensated_rms_error", axis.metrics.uncompensated_rms_error},
                    {"uncompensated_max_error", axis.metrics.uncompensated_max_error}});
  }
  return axes;
}

/// The job's kinematic limits (C2 "limits"), so that clients can draw them beside the result.
json limits_json(const Limits& limits) {
  static const char* names[] = {"velocity", "acceleration", "jerk"};
  json out = {{"command", json::object()}, {"output", json::object()}};
  for (int r = 0; r < 3; ++r) {
    const auto& c = limits.command.by_order[r];
    const auto& o = limits.output.by_order[r];
    out["command"][names[r]] = c ? json(*c) : json(nullptr);
    out["output"][names[r]] = o ? json(*o) : json(nullptr);
  }
  // Travel limits (issue 21), when given: one range for every axis or one per axis.
  const auto travel = [](const DerivativeLimits& d) {
    json ranges = json::array();
    for (const TravelRange& t : d.position)
      ranges.push_back({{"min", t.min ? json(*t.min) : json(nullptr)},
                        {"max", t.max ? json(*t.max) : json(nullptr)}});
    return ranges;
  };
  if (!limits.command.position.empty()) out["command"]["position"] = travel(limits.command);
  if (!limits.output.position.empty()) out["output"]["position"] = travel(limits.output);
  return out;
}

}  // namespace

JobManager::JobManager(const store::Store& store, ServiceMetrics& metrics,
                       JobManagerOptions options, SolveFunction solve)
    : store_(store),
      metrics_(metrics),
      options_(options),
      solve_(std::move(solve)),
      shared_(store.shared_queue()) {}

JobManager::~JobManager() {
  {
    const std::lock_guard lock(mutex_);
    accepting_ = false;
    stopping_ = true;
  }
  work_ready_.notify_all();
  for (std::thread& worker : workers_) {
    if (worker.joinable()) worker.join();
  }
  {
    const std::lock_guard lock(mutex_);
    keeper_stop_ = true;
  }
  keeper_wake_.notify_all();
  if (keeper_.joinable()) keeper_.join();
}

std::shared_ptr<JobManager::Entry> JobManager::entry_from_outcome(const json& stored) const {
  auto entry = std::make_shared<Entry>();
  entry->id = stored.at("id").get<std::string>();
  entry->created_ms = stored.value("created_ms", std::int64_t{0});
  entry->status = codec::enum_from_string<JobStatus>(stored.at("status").get<std::string>())
                      .value_or(JobStatus::kFailed);
  entry->has_result = stored.value("result_available", false);
  entry->progress = stored.value("progress", 1.0);
  entry->outcome = stored;
  entry->owner = stored.value("owner", std::string());
  entry->result_checksum = stored.value("result_checksum", std::string());
  entry->served_checksum = stored.value("served_checksum", std::string());
  entry->stored_bytes = store_.finished_bytes(entry->id);
  entry->finished_ms = stored.value("finished_ms", entry->created_ms);
  for (const char* internal :
       {"created_ms", "finished_ms", "result_bytes", "result_checksum", "served_checksum"})
    entry->outcome.erase(internal);
  return entry;
}

std::shared_ptr<JobManager::Entry> JobManager::entry_from_record(const json& record) const {
  auto entry = std::make_shared<Entry>();
  entry->id = record.value("id", std::string());
  entry->created_ms = record.value("created_ms", std::int64_t{0});
  entry->annotations = record.value("annotations", json());
  entry->owner = record.value("owner", std::string());
  auto job = std::make_shared<CompensationJob>(job_from_record(record));
  entry->toolpath = toolpath_from_record(record);
  for (const AxisJob& axis : job->axes) entry->axis_names.push_back(axis.name);
  entry->job = std::move(job);
  return entry;
}

void JobManager::restore(const std::vector<json>& outcomes, const std::vector<json>& pending,
                         std::vector<std::string>& warnings) {
  const std::lock_guard lock(mutex_);
  // Finished jobs whose outcome went with a damaged result run again, as with files.
  if (shared_) shared_->requeue_orphans();
  for (const json& stored : outcomes) {
    try {
      auto entry = entry_from_outcome(stored);
      entry->sequence = ++sequence_;
      entries_[entry->id] = std::move(entry);
    } catch (const std::exception& error) {
      warnings.push_back(std::string("skipping a stored job outcome: ") + error.what());
    }
  }
  std::vector<const json*> ordered;
  for (const json& record : pending) ordered.push_back(&record);
  std::stable_sort(ordered.begin(), ordered.end(), [](const json* a, const json* b) {
    return a->value("created_ms", std::int64_t{0}) < b->value("created_ms", std::int64_t{0});
  });
  for (const json* record : ordered) {
    if (shared_) {
      // The database queues it; any replica may run it. A record that does not decode is
      // finished as failed by the replica that claims it.
      try {
        auto entry = entry_from_record(*record);
        entry->sequence = ++sequence_;
        entries_[entry->id] = std::move(entry);
        warnings.push_back("re-queued job " + record->value("id", std::string()) +
                           " (unfinished in the shared queue)");
      } catch (const std::exception& error) {
        warnings.push_back("job " + record->value("id", std::string()) +
                           " does not decode: " + error.what());
      }
      continue;
    }
    auto entry = std::make_shared<Entry>();
    entry->id = record->value("id", std::string());
    entry->created_ms = record->value("created_ms", std::int64_t{0});
    entry->sequence = ++sequence_;
    if (!store::Store::is_safe_id(entry->id)) {
      warnings.push_back("skipping a stored job without a valid id");
      continue;
    }
    entry->annotations = record->value("annotations", json());
    entry->owner = record->value("owner", std::string());
    try {
      auto job = std::make_shared<CompensationJob>(job_from_record(*record));
      entry->toolpath = toolpath_from_record(*record);
      for (const AxisJob& axis : job->axes) entry->axis_names.push_back(axis.name);
      entry->job = std::move(job);
      entries_[entry->id] = entry;
      enqueue_locked(entry);
      warnings.push_back("re-queued job " + entry->id + " (unfinished when the service stopped)");
    } catch (const std::exception& error) {
      // Never dropped silently: it becomes a failed job that says why.
      entry->status = JobStatus::kFailed;
      entry->outcome = {
          {"id", entry->id},
          {"status", status_name(JobStatus::kFailed)},
          {"progress", 0.0},
          {"created_at", iso8601_utc(entry->created_ms)},
          {"finished_at", iso8601_utc(now_unix_ms())},
          {"axes", json::array()},
          {"result_available", false},
          {"series_id", entry->id},
          {"iteration", 0},
          {"error",
           {{"code", "requeue_failed"},
            {"message", std::string("could not re-queue after a restart: ") + error.what()}}}};
      if (!entry->owner.empty()) entry->outcome["owner"] = entry->owner;
      json stored = entry->outcome;
      stored["created_ms"] = entry->created_ms;
      try {
        store_.put_finished(entry->id, std::nullopt, stored);
      } catch (const std::exception& write_error) {
        warnings.push_back(write_error.what());
      }
      entries_[entry->id] = entry;
      warnings.push_back("job " + entry->id + " failed on re-queue: " + error.what());
    }
  }
}

void JobManager::start() {
  for (int i = 0; i < options_.workers; ++i) {
    workers_.emplace_back([this] { shared_ ? shared_worker_loop() : worker_loop(); });
  }
  if (shared_) keeper_ = std::thread([this] { keep_leases(); });
}

void JobManager::enqueue_locked(std::shared_ptr<Entry> entry) {
  queue_.push_back(std::move(entry));
  work_ready_.notify_one();
}

int JobManager::retry_after_locked() const {
  // Roughly when one queue slot frees up; whole seconds as Retry-After requires.
  const double workers = std::max(1, options_.workers);
  const double seconds = (static_cast<double>(queue_.size()) + 1.0) * mean_solve_s_ / workers;
  return static_cast<int>(std::clamp(std::ceil(seconds), 1.0, 60.0));
}

SubmitOutcome JobManager::submit(const json& body, const json& plants, CompensationJob job,
                                 json extra, std::shared_ptr<const codec::ToolpathJob> toolpath) {
  std::unique_lock lock(mutex_);
  if (!accepting_) {
    return {.kind = SubmitOutcome::Kind::kShuttingDown, .retry_after_s = retry_after_locked()};
  }
  if (queue_.size() + reserved_ >= options_.queue_capacity) {
    return {.kind = SubmitOutcome::Kind::kQueueFull, .retry_after_s = retry_after_locked()};
  }
  ++reserved_;
  auto entry = std::make_shared<Entry>();
  entry->id = new_id();
  entry->created_ms = now_unix_ms();
  entry->sequence = ++sequence_;
  lock.unlock();

  for (const AxisJob& axis : job.axes) entry->axis_names.push_back(axis.name);
  entry->job = std::make_shared<const CompensationJob>(std::move(job));
  entry->toolpath = std::move(toolpath);
  json annotations = extra.value("annotations", json::object());
  if (!annotations.contains("series_id")) {
    annotations["series_id"] = entry->id;  // a job that learns from none starts a series
    annotations["iteration"] = 0;
  }
  entry->annotations = annotations;
  entry->owner = extra.value("owner", std::string());
  json record = std::move(extra);
  record["id"] = entry->id;
  record["created_ms"] = entry->created_ms;
  record["created_at"] = iso8601_utc(entry->created_ms);
  record["job"] = body;
  record["plants"] = plants;
  record["annotations"] = std::move(annotations);
  bool accepted = true;
  try {
    // Durable before the client hears "accepted"; with a shared queue, a queued row.
    if (shared_) {
      accepted = shared_->enqueue(entry->id, record, options_.queue_capacity);
    } else {
      store_.put_job(entry->id, record);
    }
  } catch (...) {
    lock.lock();
    --reserved_;
    throw;
  }
  lock.lock();
  --reserved_;
  if (!accepted) {
    return {.kind = SubmitOutcome::Kind::kQueueFull, .retry_after_s = retry_after_locked()};
  }
  entries_[entry->id] = entry;
  if (shared_) {
    wake_ = true;
    work_ready_.notify_one();
    return {.kind = SubmitOutcome::Kind::kAccepted, .id = entry->id, .view = view_locked(*entry)};
  }
  enqueue_locked(entry);
  return {.kind = SubmitOutcome::Kind::kAccepted, .id = entry->id, .view = view_locked(*entry)};
}

void JobManager::worker_loop() {
  for (;;) {
    std::shared_ptr<Entry> entry;
    {
      std::unique_lock lock(mutex_);
      work_ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;  // queued jobs stay on disk and are re-queued on the next start
      entry = std::move(queue_.front());
      queue_.pop_front();
      entry->status = JobStatus::kRunning;
      entry->started_ms = now_unix_ms();
      ++running_;
    }
    run(entry);
    {
      const std::lock_guard lock(mutex_);
      --running_;
    }
    became_idle_.notify_all();
  }
}

void JobManager::run(const std::shared_ptr<Entry>& entry) {
  const ProgressFunction progress = [this, entry](double fraction_done) {
    entry->progress = std::clamp(fraction_done, 0.0, 1.0);
    return !entry->cancel_requested && !entry->lease_lost && !abandon_;
  };
  const auto start = std::chrono::steady_clock::now();
  std::optional<CompensationResult> result;
  std::string failure;
  try {
    result = solve_(*entry->job, progress);
  } catch (const std::exception& error) {
    failure = error.what();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  metrics_.record_solve(seconds);
  {
    const std::lock_guard lock(mutex_);
    mean_solve_s_ = 0.8 * mean_solve_s_ + 0.2 * seconds;
  }
  // Stopped for a shutdown past its grace period: no outcome, so the next start re-runs it.
  if (abandon_) return;
  if (entry->lease_lost) {
    log_line("warning", {{"event", "lease_lost"}, {"job", entry->id}, {"result", "discarded"}});
    return;
  }

  json outcome = {{"id", entry->id},
                  {"created_at", iso8601_utc(entry->created_ms)},
                  {"started_at", iso8601_utc(entry->started_ms)},
                  {"finished_at", iso8601_utc(now_unix_ms())}};
  if (entry->job) outcome["limits"] = limits_json(entry->job->limits);
  const auto annotate = [&](json& view) { annotate_view(view, entry->annotations); };
  if (entry->cancel_requested) {
    outcome["progress"] = entry->progress.load();
    outcome["axes"] = axes_names_json(entry->axis_names);
    annotate(outcome);
    finish(entry, JobStatus::kCancelled, std::move(outcome), nullptr);
    return;
  }
  if (!result) {
    outcome["progress"] = 1.0;
    outcome["axes"] = axes_names_json(entry->axis_names);
    outcome["error"] = {{"code", "solver_error"}, {"message", failure}};
    annotate(outcome);
    finish(entry, JobStatus::kFailed, std::move(outcome), nullptr);
    return;
  }
  json annotated = codec::result_to_json(
      *result, entry->id, {.include_desired = true, .include_uncompensated_output = true});
  annotate_result(annotated, entry->annotations);
  if (entry->toolpath) annotated["toolpath"] = codec::toolpath_result_json(*entry->toolpath);
  auto result_json = std::make_shared<const json>(std::move(annotated));
  const JobStatus status = result->succeeded() ? JobStatus::kSucceeded : JobStatus::kFailed;
  outcome["progress"] = 1.0;
  outcome["axes"] = summary_axes(*result);
  annotate(outcome);
  // The series view shows each iteration's learning figures without loading results.
  for (std::size_t a = 0; a < outcome["axes"].size() && a < result_json->at("axes").size(); ++a) {
    const json& axis = result_json->at("axes")[a];
    if (axis.contains("learning")) outcome["axes"][a]["learning"] = axis.at("learning");
  }
  if (result_json->contains("contour")) outcome["contour"] = result_json->at("contour");
  outcome["solver"] = {{"status", result_json->at("solver").at("status")},
                       {"iterations", result->solver.iterations},
                       {"solve_ms", result->solver.solve_ms}};
  if (result_json->contains("error")) outcome["error"] = result_json->at("error");
  finish(entry, status, std::move(outcome), std::move(result_json));
}

void JobManager::finish(const std::shared_ptr<Entry>& entry, JobStatus status, json outcome,
                        std::shared_ptr<const json> result) {
  outcome["status"] = status_name(status);
  outcome["result_available"] = result != nullptr;
  if (!entry->owner.empty()) outcome["owner"] = entry->owner;
  const std::int64_t finished_ms = now_unix_ms();
  json stored = outcome;
  stored["created_ms"] = entry->created_ms;
  stored["finished_ms"] = finished_ms;
  // Stored before it is published: "succeeded" means the result is on disk (two more fsyncs,
  // ~35 ms each on the test VM, before the status changes). Until then the job is running.
  std::string checksum;
  std::string served_checksum;
  if (!store_finished(*entry, status, outcome, stored, result, checksum, served_checksum)) return;
  {
    const std::lock_guard lock(mutex_);
    entry->status = status;
    entry->has_result = result != nullptr;
    entry->result_checksum = checksum;
    entry->served_checksum = result ? served_checksum : std::string();
    entry->finished_ms = finished_ms;
    entry->progress = outcome.value("progress", 1.0);
    entry->outcome = std::move(outcome);
    entry->job.reset();
    entry->toolpath.reset();
  }
  if (result) cache_result(entry->id, result);
  const std::uint64_t bytes = store_.finished_bytes(entry->id);
  {
    const std::lock_guard lock(mutex_);
    entry->stored_bytes = bytes;
  }
  notify_finished(entry->id, status);
  enforce_retention();
}

bool JobManager::store_finished(const Entry& entry, JobStatus& status, json& outcome, json& stored,
                                std::shared_ptr<const json>& result, std::string& checksum,
                                std::string& served_checksum) {
  // false: another replica holds the lease now; nothing was written.
  const auto write = [&]() {
    const auto full = [&] {
      return result ? std::optional<std::string>(
                          result->dump(-1, ' ', false, json::error_handler_t::replace))
                    : std::nullopt;
    };
    if (shared_) {
      // One transaction under the lease: the served and the full text are in memory together
      // (the served one is the smaller: it lacks two series of each axis).
      const auto sums = shared_->finish(
          entry.id, options_.replica_id, entry.claim,
          result ? std::optional<std::string>(served_result_text(*result)) : std::nullopt, full(),
          stored, status_name(status));
      if (!sums) return false;
      checksum = sums->result;
      served_checksum = sums->served;
      return true;
    }
    // What GET /result streams from disk; one string at a time, never beside the full one.
    if (result) served_checksum = store_.put_served_result(entry.id, served_result_text(*result));
    stored["served_checksum"] = served_checksum;
    checksum = store_.put_finished(entry.id, full(), stored);
    return true;
  };
  const auto lost = [&] {
    log_line("warning", {{"event", "lease_lost"}, {"job", entry.id}, {"result", "discarded"}});
    return false;
  };
  try {
    return write() || lost();
  } catch (const store::StorageError& error) {
    log_line("error", {{"event", "store_failed"}, {"job", entry.id}, {"message", error.what()}});
    // A database out of reach: the lease runs out and a replica runs the job again.
    if (shared_ && error.unreachable()) return false;
    // Not kept: a result that is not on disk would vanish with the process. The job says so;
    // if even this outcome cannot be written, the job record is still unfinished on disk and
    // the next start runs it again (and says so in its log and /health).
    const json finished_ms = stored.at("finished_ms");
    status = JobStatus::kFailed;
    result.reset();
    outcome["status"] = status_name(status);
    outcome["result_available"] = false;
    outcome.erase("solver");
    outcome["error"] = {{"code", "storage_error"},
                        {"message", "the result could not be stored (" + error.reason() +
                                        "); it was not kept: resubmit the job"}};
    stored = outcome;
    stored["created_ms"] = entry.created_ms;
    stored["finished_ms"] = finished_ms;
    try {
      return write() || lost();
    } catch (const store::StorageError& again) {
      log_line("error", {{"event", "store_failed"}, {"job", entry.id}, {"message", again.what()}});
      return !shared_;
    }
  }
}

void JobManager::shared_worker_loop() {
  // Claims are polled: another replica's submit wakes no one here.
  constexpr auto kPoll = std::chrono::milliseconds(200);
  for (;;) {
    {
      const std::lock_guard lock(mutex_);
      if (stopping_) return;  // queued jobs stay in the database for any replica
    }
    std::optional<store::ClaimedJob> claimed;
    try {
      claimed = shared_->claim(options_.replica_id, options_.lease);
    } catch (const std::exception& error) {
      log_line("error", {{"event", "claim_failed"}, {"message", error.what()}});
      std::unique_lock lock(mutex_);
      work_ready_.wait_for(lock, std::chrono::seconds(1), [this] { return stopping_; });
      continue;
    }
    if (!claimed) {
      std::unique_lock lock(mutex_);
      work_ready_.wait_for(lock, kPoll, [this] { return stopping_ || wake_; });
      wake_ = false;
      continue;
    }
    const std::shared_ptr<Entry> entry = adopt(*claimed);
    if (!entry) continue;
    {
      const std::lock_guard lock(mutex_);
      ++running_;
    }
    run(entry);
    {
      const std::lock_guard lock(mutex_);
      --running_;
      leased_.erase(std::remove(leased_.begin(), leased_.end(), entry), leased_.end());
    }
    became_idle_.notify_all();
  }
}

std::shared_ptr<JobManager::Entry> JobManager::adopt(const store::ClaimedJob& claimed) {
  std::shared_ptr<Entry> entry;
  try {
    entry = entry_from_record(claimed.record);
  } catch (const std::exception& error) {
    // Never dropped silently: it becomes a failed job that says why.
    entry = std::make_shared<Entry>();
    entry->id = claimed.record.value("id", std::string());
    entry->created_ms = claimed.record.value("created_ms", std::int64_t{0});
    entry->owner = claimed.record.value("owner", std::string());
    entry->claim = claimed.claim;
    json outcome = {
        {"id", entry->id},
        {"progress", 0.0},
        {"created_at", iso8601_utc(entry->created_ms)},
        {"finished_at", iso8601_utc(now_unix_ms())},
        {"axes", json::array()},
        {"series_id", entry->id},
        {"iteration", 0},
        {"error",
         {{"code", "requeue_failed"},
          {"message", std::string("the stored job does not decode: ") + error.what()}}}};
    {
      const std::lock_guard lock(mutex_);
      entry->sequence = ++sequence_;
      entries_[entry->id] = entry;
    }
    finish(entry, JobStatus::kFailed, std::move(outcome), nullptr);
    return nullptr;
  }
  entry->claim = claimed.claim;
  entry->status = JobStatus::kRunning;
  entry->started_ms = claimed.started_ms;
  entry->cancel_requested = claimed.cancel_requested;
  const std::lock_guard lock(mutex_);
  const auto known = entries_.find(entry->id);
  entry->sequence = known != entries_.end() ? known->second->sequence : ++sequence_;
  entries_[entry->id] = entry;
  leased_.push_back(entry);
  return entry;
}

void JobManager::keep_leases() {
  const auto every = std::max(options_.lease / 3, std::chrono::milliseconds(50));
  std::unique_lock lock(mutex_);
  for (;;) {
    keeper_wake_.wait_for(lock, every, [this] { return keeper_stop_; });
    if (keeper_stop_) return;
    const std::vector<std::shared_ptr<Entry>> leased = leased_;
    lock.unlock();
    bool reachable = true;
    const auto failed = [&](const store::StorageError& error) {
      if (error.unreachable()) reachable = false;
      log_line("error", {{"event", "lease_keeping_failed"}, {"message", error.what()}});
    };
    for (const std::shared_ptr<Entry>& entry : leased) {
      try {
        const store::Renewal renewal = shared_->renew(entry->id, options_.replica_id, entry->claim,
                                                      options_.lease, entry->progress.load());
        if (!renewal.ours) entry->lease_lost = true;  // its solve stops at its next check
        if (renewal.cancel_requested) entry->cancel_requested = true;
      } catch (const store::StorageError& error) {
        failed(error);
      }
    }
    try {
      // The reaper: any replica queues again what a dead replica held.
      const std::vector<std::string> expired = shared_->requeue_expired();
      if (!expired.empty()) {
        log_line("warning", {{"event", "leases_expired"}, {"jobs", expired}});
        work_ready_.notify_all();
      }
    } catch (const store::StorageError& error) {
      failed(error);
    }
    store_reachable_ = reachable;
    lock.lock();
  }
}

void JobManager::sync(const store::QueueState& state) const {
  std::shared_ptr<Entry> entry;
  {
    const std::lock_guard lock(mutex_);
    const auto found = entries_.find(state.id);
    if (found != entries_.end()) {
      entry = found->second;
      // Finished is final; a job this replica runs is known best here.
      if (is_finished(entry->status)) return;
      if (std::find(leased_.begin(), leased_.end(), entry) != leased_.end()) return;
    }
  }
  std::shared_ptr<Entry> fresh;
  if (state.finished()) {
    const auto stored = shared_->load_outcome(state.id);
    if (!stored) return;  // its outcome went with a damaged result: runs again on a start
    fresh = entry_from_outcome(*stored);
  } else if (!entry) {
    const auto record = store_.load_job(state.id);
    if (!record) return;
    try {
      fresh = entry_from_record(*record);
    } catch (const std::exception&) {
      return;  // the replica that claims it finishes it as failed
    }
  }
  const std::lock_guard lock(mutex_);
  if (fresh) {
    const auto found = entries_.find(state.id);
    fresh->sequence = found != entries_.end() ? found->second->sequence : ++sequence_;
    if (found != entries_.end() && is_finished(found->second->status)) return;
    entries_[state.id] = fresh;
    entry = fresh;
  }
  if (state.finished()) return;
  entry->status = state.state == "running" ? JobStatus::kRunning : JobStatus::kQueued;
  entry->progress = state.progress;
  entry->cancel_requested = state.cancel_requested;
  entry->started_ms = state.started_ms;
  entry->queue_position = state.queue_position;
}

void JobManager::refresh(const std::string& id) const {
  if (!shared_) return;
  const auto state = shared_->state(id);
  if (state) {
    sync(*state);
    return;
  }
  const std::lock_guard lock(mutex_);
  const auto found = entries_.find(id);
  if (found != entries_.end() && is_finished(found->second->status)) entries_.erase(found);
}

void JobManager::refresh_all() const {
  if (!shared_) return;
  const std::vector<store::QueueState> states = shared_->states();
  for (const store::QueueState& state : states) sync(state);
  std::vector<std::string> known;
  for (const store::QueueState& state : states) known.push_back(state.id);
  std::sort(known.begin(), known.end());
  const std::lock_guard lock(mutex_);
  // Deleted through another replica (DELETE, retention).
  std::erase_if(entries_, [&](const auto& item) {
    return is_finished(item.second->status) &&
           !std::binary_search(known.begin(), known.end(), item.first);
  });
}

RemoveOutcome JobManager::remove(const std::string& id) {
  refresh(id);
  {
    const std::lock_guard lock(mutex_);
    const auto found = entries_.find(id);
    if (found == entries_.end()) return RemoveOutcome::kNotFound;
    if (!is_finished(found->second->status)) return RemoveOutcome::kNotFinished;
    entries_.erase(found);  // from now on it is unknown; the files follow
  }
  {
    const std::lock_guard lock(cache_mutex_);
    cache_.remove_if([&](const auto& cached) { return cached.first == id; });
  }
  store_.remove_finished(id);
  const std::lock_guard lock(listeners_mutex_);
  for (const RemoveListener& listener : remove_listeners_) listener(id);
  return RemoveOutcome::kRemoved;
}

std::size_t JobManager::enforce_retention() {
  const Retention& keep = options_.retention;
  if (keep.max_jobs == 0 && keep.max_bytes == 0 && keep.max_age.count() == 0) return 0;
  std::vector<std::string> doomed;
  {
    const std::lock_guard lock(mutex_);
    std::vector<const Entry*> finished;
    std::uint64_t bytes = 0;
    for (const auto& [id, entry] : entries_) {
      if (!is_finished(entry->status)) continue;
      finished.push_back(entry.get());
      bytes += entry->stored_bytes;
    }
    std::sort(finished.begin(), finished.end(), [](const Entry* a, const Entry* b) {
      return a->finished_ms != b->finished_ms ? a->finished_ms < b->finished_ms
                                              : a->sequence < b->sequence;
    });
    const std::int64_t oldest_kept = now_unix_ms() - keep.max_age.count();
    std::size_t count = finished.size();
    for (const Entry* entry : finished) {  // oldest first
      const bool too_many = keep.max_jobs > 0 && count > keep.max_jobs;
      const bool too_big = keep.max_bytes > 0 && bytes > keep.max_bytes;
      const bool too_old = keep.max_age.count() > 0 && entry->finished_ms < oldest_kept;
      if (!too_many && !too_big && !too_old) break;
      doomed.push_back(entry->id);
      --count;
      bytes -= entry->stored_bytes;
    }
  }
  std::size_t removed = 0;
  for (const std::string& id : doomed) {
    try {
      if (remove(id) == RemoveOutcome::kRemoved) ++removed;
    } catch (const std::exception& error) {
      log_line("error", {{"event", "retention_failed"}, {"job", id}, {"message", error.what()}});
    }
  }
  if (removed > 0) {
    evicted_ += removed;
    log_line("info", {{"event", "retention"}, {"deleted_jobs", removed}});
  }
  return removed;
}

void JobManager::add_remove_listener(RemoveListener listener) {
  const std::lock_guard lock(listeners_mutex_);
  remove_listeners_.push_back(std::move(listener));
}

std::uint64_t JobManager::stored_bytes() const {
  const std::lock_guard lock(mutex_);
  std::uint64_t bytes = 0;
  for (const auto& [id, entry] : entries_) bytes += entry->stored_bytes;
  return bytes;
}

void JobManager::add_finish_listener(FinishListener listener) {
  const std::lock_guard lock(listeners_mutex_);
  listeners_.push_back(std::move(listener));
}

void JobManager::notify_finished(const std::string& id, JobStatus status) const {
  const std::lock_guard lock(listeners_mutex_);
  for (const FinishListener& listener : listeners_) listener(id, status);
}

json JobManager::view_locked(const Entry& entry) const {
  if (is_finished(entry.status)) return entry.outcome;
  json view = {{"id", entry.id},
               {"status", status_name(entry.status)},
               {"progress", entry.status == JobStatus::kQueued ? 0.0 : entry.progress.load()},
               {"created_at", iso8601_utc(entry.created_ms)},
               {"axes", axes_names_json(entry.axis_names)},
               {"result_available", false}};
  if (!entry.owner.empty()) view["owner"] = entry.owner;
  if (entry.job) view["limits"] = limits_json(entry.job->limits);
  if (entry.status == JobStatus::kRunning) {
    view["started_at"] = iso8601_utc(entry.started_ms);
    if (entry.cancel_requested) view["cancel_requested"] = true;
  } else if (shared_) {
    view["queue_position"] = entry.queue_position;
  } else {
    const auto position = std::find_if(queue_.begin(), queue_.end(),
                                       [&](const auto& queued) { return queued.get() == &entry; });
    view["queue_position"] = std::distance(queue_.begin(), position);
  }
  annotate_view(view, entry.annotations);
  return view;
}

std::optional<json> JobManager::record(const std::string& id) const {
  refresh(id);
  {
    const std::lock_guard lock(mutex_);
    if (entries_.find(id) == entries_.end()) return std::nullopt;
  }
  return store_.load_job(id);
}

std::optional<json> JobManager::view(const std::string& id) const {
  refresh(id);
  const std::lock_guard lock(mutex_);
  const auto found = entries_.find(id);
  if (found == entries_.end()) return std::nullopt;
  return view_locked(*found->second);
}

std::optional<std::string> JobManager::owner(const std::string& id) const {
  refresh(id);
  const std::lock_guard lock(mutex_);
  const auto found = entries_.find(id);
  if (found == entries_.end()) return std::nullopt;
  return found->second->owner;
}

std::vector<json> JobManager::list(std::size_t limit, const Caller& caller) const {
  refresh_all();
  const std::lock_guard lock(mutex_);
  std::vector<const Entry*> ordered;
  ordered.reserve(entries_.size());
  for (const auto& [id, entry] : entries_) {
    if (caller.sees(entry->owner)) ordered.push_back(entry.get());
  }
  std::sort(ordered.begin(), ordered.end(), [](const Entry* a, const Entry* b) {
    if (a->created_ms != b->created_ms) return a->created_ms > b->created_ms;
    return a->sequence > b->sequence;
  });
  std::vector<json> views;
  for (std::size_t i = 0; i < ordered.size() && i < limit; ++i) {
    views.push_back(view_locked(*ordered[i]));
  }
  return views;
}

CancelOutcome JobManager::cancel(const std::string& id) {
  std::shared_ptr<Entry> entry;
  if (shared_) {
    // Any replica: the flag is in the row; the replica running the job reads it when it
    // renews its lease. A queued job is claimed here to be finished as cancelled.
    switch (shared_->request_cancel(id)) {
      case store::CancelState::kNotFound:
        refresh(id);
        return CancelOutcome::kNotFound;
      case store::CancelState::kFinished:
        refresh(id);
        return CancelOutcome::kAlreadyFinished;
      case store::CancelState::kRunning: {
        const std::lock_guard lock(mutex_);
        const auto found = entries_.find(id);
        if (found != entries_.end()) found->second->cancel_requested = true;
        return CancelOutcome::kCancelling;
      }
      case store::CancelState::kQueued:
        break;
    }
    const auto claimed = shared_->claim(options_.replica_id, options_.lease, id);
    if (!claimed) return CancelOutcome::kCancelling;  // a replica took it meanwhile
    entry = adopt(*claimed);
    if (!entry) return CancelOutcome::kAlreadyFinished;  // did not decode: finished as failed
    {
      const std::lock_guard lock(mutex_);
      leased_.erase(std::remove(leased_.begin(), leased_.end(), entry), leased_.end());
    }
  } else {
    const std::lock_guard lock(mutex_);
    const auto found = entries_.find(id);
    if (found == entries_.end()) return CancelOutcome::kNotFound;
    entry = found->second;
    if (is_finished(entry->status)) return CancelOutcome::kAlreadyFinished;
    if (entry->status == JobStatus::kRunning) {
      entry->cancel_requested = true;
      return CancelOutcome::kCancelling;
    }
    queue_.erase(std::remove(queue_.begin(), queue_.end(), entry), queue_.end());
    entry->status = JobStatus::kRunning;  // owned by this call now; no worker can pick it
  }
  json outcome = {{"id", entry->id},
                  {"created_at", iso8601_utc(entry->created_ms)},
                  {"finished_at", iso8601_utc(now_unix_ms())},
                  {"progress", 0.0},
                  {"axes", axes_names_json(entry->axis_names)}};
  annotate_view(outcome, entry->annotations);
  finish(entry, JobStatus::kCancelled, std::move(outcome), nullptr);
  return CancelOutcome::kCancelled;
}

std::optional<JobStatus> JobManager::status(const std::string& id) const {
  refresh(id);
  const std::lock_guard lock(mutex_);
  const auto found = entries_.find(id);
  if (found == entries_.end()) return std::nullopt;
  return found->second->status;
}

void JobManager::cache_result(const std::string& id, std::shared_ptr<const json> result) const {
  const std::lock_guard lock(cache_mutex_);
  cache_.remove_if([&](const auto& cached) { return cached.first == id; });
  cache_.emplace_front(id, std::move(result));
  while (cache_.size() > options_.result_cache_entries) cache_.pop_back();
}

void JobManager::mark_damaged(const std::string& id, const store::DamagedFile& damaged) const {
  // Said as it is: the job finished, but what it stored is gone. The next start runs it
  // again (the store removed its outcome).
  log_line("error", {{"event", "result_damaged"}, {"job", id}, {"message", damaged.what()}});
  const std::lock_guard lock(mutex_);
  const auto found = entries_.find(id);
  if (found == entries_.end()) return;
  Entry& entry = *found->second;
  entry.has_result = false;
  entry.status = JobStatus::kFailed;
  entry.outcome["status"] = status_name(JobStatus::kFailed);
  entry.outcome["result_available"] = false;
  entry.outcome["error"] = {{"code", "storage_error"},
                            {"message",
                             "the stored result was damaged and is not served; the service "
                             "runs the job again on its next start, or resubmit it"}};
}

std::optional<std::filesystem::path> JobManager::result_file(const std::string& id,
                                                             bool all_series) const {
  refresh(id);
  std::string full;
  std::string served;
  bool verified = false;
  {
    const std::lock_guard lock(mutex_);
    const auto found = entries_.find(id);
    if (found == entries_.end() || !found->second->has_result) return std::nullopt;
    // Without a served file (stores of older builds) the result is served from memory.
    if (found->second->served_checksum.empty()) return std::nullopt;
    full = found->second->result_checksum;
    served = found->second->served_checksum;
    verified = found->second->files_verified;
  }
  // Both files are checked once per process, as a parsed result is checked once when it is
  // loaded into the cache: damage in either is not served (it runs again on the next start).
  if (!verified) {
    try {
      store_.result_file(id, false, full);
      store_.result_file(id, true, served);
    } catch (const store::DamagedFile& damaged) {
      mark_damaged(id, damaged);
      throw;
    }
    const std::lock_guard lock(mutex_);
    const auto found = entries_.find(id);
    if (found != entries_.end()) found->second->files_verified = true;
  }
  return store_.result_file(id, !all_series, "");
}

std::shared_ptr<const json> JobManager::result(const std::string& id) const {
  refresh(id);
  {
    const std::lock_guard lock(mutex_);
    const auto found = entries_.find(id);
    if (found == entries_.end() || !found->second->has_result) return nullptr;
  }
  {
    const std::lock_guard lock(cache_mutex_);
    for (auto it = cache_.begin(); it != cache_.end(); ++it) {
      if (it->first != id) continue;
      cache_.splice(cache_.begin(), cache_, it);  // most recently used first
      return cache_.front().second;
    }
  }
  std::string checksum;
  {
    const std::lock_guard lock(mutex_);
    const auto found = entries_.find(id);
    if (found == entries_.end() || !found->second->has_result) return nullptr;
    checksum = found->second->result_checksum;
  }
  std::optional<std::string> text;
  try {
    text = store_.load_result(id, checksum);
  } catch (const store::DamagedFile& damaged) {
    mark_damaged(id, damaged);
    throw;
  }
  if (!text) return nullptr;
  auto parsed = std::make_shared<const json>(json::parse(*text));
  cache_result(id, parsed);
  return parsed;
}

JobGauges JobManager::gauges() const {
  JobGauges gauges;
  gauges.queue_capacity = options_.queue_capacity;
  gauges.workers = options_.workers;
  for (const auto& [status, name] : codec::EnumTable<JobStatus>::entries) {
    gauges.jobs_by_status[std::string(name)] = 0;
  }
  const std::lock_guard lock(mutex_);
  gauges.queue_depth = queue_.size();
  for (const auto& [id, entry] : entries_) ++gauges.jobs_by_status[status_name(entry->status)];
  return gauges;
}

bool JobManager::drain(std::chrono::milliseconds grace) {
  std::unique_lock lock(mutex_);
  accepting_ = false;
  stopping_ = true;
  work_ready_.notify_all();
  bool drained = became_idle_.wait_for(lock, grace, [this] { return running_ == 0; });
  if (!drained) {
    // Past the grace period: ask core to stop (when it can) and leave the jobs unfinished on
    // disk, so that they are re-run on the next start rather than reported as cancelled.
    abandon_ = true;
    became_idle_.wait_for(lock, std::chrono::seconds(2), [this] { return running_ == 0; });
  }
  const bool idle = running_ == 0;
  lock.unlock();
  if (!drained && shared_) {
    // What this replica gives up goes back to the queue now, not when its lease runs out.
    try {
      shared_->release(options_.replica_id);
    } catch (const store::StorageError& error) {
      log_line("error", {{"event", "release_failed"}, {"message", error.what()}});
    }
  }
  if (idle) {
    for (std::thread& worker : workers_) {
      if (worker.joinable()) worker.join();
    }
  }
  return drained;
}

}  // namespace quell::service
