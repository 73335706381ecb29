// PostgresStore as the shared job queue of replicas (shared_queue.hpp, server/README.md).
// Every statement guards on the lease (lease_owner, claims): a replica whose lease expired
// and was taken can neither renew nor finish, so a job gets exactly one result.
#include <string>
#include <system_error>

#include "checksum.hpp"
#include "pg_body.hpp"
#include "pg_connection.hpp"
#include "quell/store/postgres_store.hpp"

namespace quell::store {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using pg::checked;
using pg::Connection;
using pg::Param;
using pg::Rows;

std::string seconds_text(std::chrono::milliseconds lease) {
  return std::to_string(static_cast<double>(lease.count()) / 1e3);
}

// Columns: id, body, compressed, bytes, claims, started_ms, cancel_requested.
constexpr const char* kClaimOldest =
    "UPDATE jobs SET state = 'running', lease_owner = $1, "
    "lease_until = now() + make_interval(secs => $2::double precision), claims = claims + 1, "
    "progress = 0, started_ms = (extract(epoch FROM clock_timestamp()) * 1000)::bigint "
    "WHERE id = (SELECT id FROM jobs WHERE state = 'queued' ORDER BY created_at, id "
    "FOR UPDATE SKIP LOCKED LIMIT 1) "
    "RETURNING id, body, compressed, bytes, claims, started_ms, cancel_requested";
constexpr const char* kClaimOne =
    "UPDATE jobs SET state = 'running', lease_owner = $1, "
    "lease_until = now() + make_interval(secs => $2::double precision), claims = claims + 1, "
    "progress = 0, started_ms = (extract(epoch FROM clock_timestamp()) * 1000)::bigint "
    "WHERE id = (SELECT id FROM jobs WHERE id = $3 AND state = 'queued' "
    "FOR UPDATE SKIP LOCKED) "
    "RETURNING id, body, compressed, bytes, claims, started_ms, cancel_requested";

// Columns: id, state, progress (text), cancel_requested, started_ms, queue_position.
constexpr const char* kStates =
    "SELECT id, state, progress::text, cancel_requested, coalesce(started_ms, 0), "
    "CASE WHEN state = 'queued' THEN row_number() OVER (PARTITION BY state = 'queued' "
    "ORDER BY created_at, id) - 1 ELSE 0 END FROM jobs";
constexpr const char* kState =
    "SELECT id, state, progress::text, cancel_requested, coalesce(started_ms, 0), "
    "CASE WHEN state = 'queued' THEN (SELECT count(*) FROM jobs q WHERE q.state = 'queued' "
    "AND (q.created_at, q.id) < (j.created_at, j.id)) ELSE 0 END FROM jobs j WHERE id = $1";

QueueState state_at(const Rows& rows, int row) {
  QueueState state;
  state.id = std::string(rows.bytes(row, 0));
  state.state = std::string(rows.bytes(row, 1));
  state.progress = std::stod(std::string(rows.bytes(row, 2)));
  state.cancel_requested = rows.boolean(row, 3);
  state.started_ms = rows.int8(row, 4);
  state.queue_position = rows.int8(row, 5);
  return state;
}

std::vector<std::string> ids_of(const Rows& rows) {
  std::vector<std::string> ids;
  for (int row = 0; row < rows.size(); ++row) ids.emplace_back(rows.bytes(row, 0));
  return ids;
}

}  // namespace

bool PostgresStore::enqueue(const std::string& id, const json& record, std::size_t capacity) const {
  bool accepted = false;
  const std::string text = record.dump();
  pool_->transaction([&](Connection& db) {
    const Rows queued = db.exec("SELECT count(*) FROM jobs WHERE state = 'queued'");
    accepted = static_cast<std::size_t>(queued.int8(0, 0)) < capacity;
    if (!accepted) return;
    // An upsert: the pool runs this again after a connection that broke mid-commit.
    pg::put_body(db,
                 "INSERT INTO jobs (id, body, compressed, bytes) VALUES ($1, $2, $3, $4) "
                 "ON CONFLICT (id) DO NOTHING",
                 {Param::text(checked(id))}, text);
  });
  return accepted;
}

std::optional<ClaimedJob> PostgresStore::claim(const std::string& owner,
                                               std::chrono::milliseconds lease,
                                               const std::string& only_id) const {
  std::optional<ClaimedJob> claimed;
  const std::string seconds = seconds_text(lease);
  pool_->transaction([&](Connection& db) {
    claimed.reset();
    const Rows rows = only_id.empty()
                          ? db.exec(kClaimOldest, {Param::text(owner), Param::text(seconds)})
                          : db.exec(kClaimOne, {Param::text(owner), Param::text(seconds),
                                                Param::text(checked(only_id))});
    if (rows.size() != 1) return;
    ClaimedJob job;
    job.claim = rows.int4(0, 4);
    job.started_ms = rows.int8(0, 5);
    job.cancel_requested = rows.boolean(0, 6);
    try {
      job.record = pg::json_at(rows, 0, 1);
    } catch (const std::exception&) {
      job.record = {{"id", std::string(rows.bytes(0, 0))}};  // fails to decode: job says why
    }
    claimed = std::move(job);
  });
  return claimed;
}

Renewal PostgresStore::renew(const std::string& id, const std::string& owner, int claim,
                             std::chrono::milliseconds lease, double progress) const {
  Renewal renewal;
  const std::string claim_text = std::to_string(claim);
  const std::string seconds = seconds_text(lease);
  const std::string progress_text = std::to_string(progress);
  pool_->run([&](Connection& db) {
    const Rows rows = db.exec(
        "UPDATE jobs SET lease_until = now() + make_interval(secs => $4::double precision), "
        "progress = $5::double precision "
        "WHERE id = $1 AND state = 'running' AND lease_owner = $2 AND claims = $3::integer "
        "RETURNING cancel_requested",
        {Param::text(checked(id)), Param::text(owner), Param::text(claim_text),
         Param::text(seconds), Param::text(progress_text)});
    renewal.ours = rows.size() == 1;
    renewal.cancel_requested = renewal.ours && rows.boolean(0, 0);
  });
  return renewal;
}

std::vector<std::string> PostgresStore::requeue_expired() const {
  std::vector<std::string> ids;
  pool_->run([&](Connection& db) {
    ids =
        ids_of(db.exec("UPDATE jobs SET state = 'queued', lease_owner = NULL, lease_until = NULL "
                       "WHERE state = 'running' AND lease_until < now() RETURNING id"));
  });
  return ids;
}

void PostgresStore::release(const std::string& owner) const {
  pool_->run([&](Connection& db) {
    db.exec(
        "UPDATE jobs SET state = 'queued', lease_owner = NULL, lease_until = NULL "
        "WHERE state = 'running' AND lease_owner = $1",
        {Param::text(owner)});
  });
}

std::vector<std::string> PostgresStore::requeue_orphans() const {
  std::vector<std::string> ids;
  pool_->run([&](Connection& db) {
    ids = ids_of(
        db.exec("UPDATE jobs SET state = 'queued', lease_owner = NULL, lease_until = NULL "
                "WHERE state NOT IN ('queued', 'running') "
                "AND NOT EXISTS (SELECT 1 FROM outcomes o WHERE o.job_id = jobs.id) RETURNING id"));
  });
  return ids;
}

std::optional<FinishedChecksums> PostgresStore::finish(
    const std::string& id, const std::string& owner, int claim,
    const std::optional<std::string>& served_text, const std::optional<std::string>& result_json,
    const json& outcome, const std::string& status) const {
  FinishedChecksums sums;
  json stored = outcome;
  if (served_text) {
    sums.served = checksum_of(*served_text);
    stored["served_checksum"] = sums.served;
  }
  if (result_json) {
    sums.result = checksum_of(*result_json);
    stored["result_bytes"] = result_json->size();
    stored["result_checksum"] = sums.result;
  }
  const std::string outcome_text = stored.dump();
  const std::string claim_text = std::to_string(claim);
  bool ours = false;
  pool_->transaction([&](Connection& db) {
    // The row lock holds off a reaper and a second finisher until this commits.
    ours = db.exec(
                 "SELECT 1 FROM jobs WHERE id = $1 AND state = 'running' AND lease_owner = $2 "
                 "AND claims = $3::integer FOR UPDATE",
                 {Param::text(checked(id)), Param::text(owner), Param::text(claim_text)})
               .size() == 1;
    if (!ours) return;
    const char* upsert_result =
        "INSERT INTO results (job_id, kind, checksum, body, compressed, bytes) "
        "VALUES ($1, $2, $3, $4, $5, $6) ON CONFLICT (job_id, kind) "
        "DO UPDATE SET checksum = $3, body = $4, compressed = $5, bytes = $6";
    static const std::string served = "served";
    static const std::string full = "full";
    if (served_text) {
      pg::put_body(db, upsert_result,
                   {Param::text(id), Param::text(served), Param::text(sums.served)}, *served_text);
    }
    if (result_json) {
      pg::put_body(db, upsert_result,
                   {Param::text(id), Param::text(full), Param::text(sums.result)}, *result_json);
    }
    pg::put_body(db,
                 "INSERT INTO outcomes (job_id, body, compressed, bytes) VALUES ($1, $2, $3, $4) "
                 "ON CONFLICT (job_id) DO UPDATE SET body = $2, compressed = $3, bytes = $4",
                 {Param::text(id)}, outcome_text);
    db.exec(
        "UPDATE jobs SET state = $2, lease_owner = NULL, lease_until = NULL, "
        "finishes = finishes + 1 WHERE id = $1",
        {Param::text(id), Param::text(status)});
  });
  if (!ours) return std::nullopt;
  std::error_code ignored;
  fs::remove(cache_file(id, false), ignored);
  fs::remove(cache_file(id, true), ignored);
  return sums;
}

CancelState PostgresStore::request_cancel(const std::string& id) const {
  CancelState found = CancelState::kNotFound;
  pool_->run([&](Connection& db) {
    const Rows rows = db.exec(
        "UPDATE jobs SET cancel_requested = true "
        "WHERE id = $1 AND state IN ('queued', 'running') RETURNING state",
        {Param::text(checked(id))});
    if (rows.size() == 1) {
      found = rows.bytes(0, 0) == "queued" ? CancelState::kQueued : CancelState::kRunning;
      return;
    }
    const bool exists = db.exec("SELECT 1 FROM jobs WHERE id = $1", {Param::text(id)}).size() == 1;
    found = exists ? CancelState::kFinished : CancelState::kNotFound;
  });
  return found;
}

std::vector<QueueState> PostgresStore::states() const {
  std::vector<QueueState> states;
  pool_->run([&](Connection& db) {
    const Rows rows = db.exec(kStates);
    states.clear();
    for (int row = 0; row < rows.size(); ++row) states.push_back(state_at(rows, row));
  });
  return states;
}

std::optional<QueueState> PostgresStore::state(const std::string& id) const {
  std::optional<QueueState> state;
  if (!is_safe_id(id)) return state;
  pool_->run([&](Connection& db) {
    const Rows rows = db.exec(kState, {Param::text(id)});
    if (rows.size() == 1) state = state_at(rows, 0);
  });
  return state;
}

std::optional<json> PostgresStore::load_outcome(const std::string& id) const {
  std::optional<json> outcome;
  pool_->run([&](Connection& db) {
    const Rows rows = db.exec("SELECT body, compressed, bytes FROM outcomes WHERE job_id = $1",
                              {Param::text(checked(id))});
    if (rows.size() == 1) outcome = pg::json_at(rows, 0, 0);
  });
  return outcome;
}

bool PostgresStore::reachable() const {
  try {
    pool_->run([&](Connection& db) { db.exec("SELECT 1"); });
    return true;
  } catch (const StorageError&) {
    return false;
  }
}

}  // namespace quell::store
