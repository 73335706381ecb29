#include "pg_schema.hpp"

#include <array>
#include <string>
#include <system_error>

#include "quell/store/atomic_file.hpp"

namespace quell::store::pg {
namespace {

// Every stored object is a body (JSON text, deflated when large: `compressed`) with the
// length of its text (`bytes`: sizes and retention do not depend on compression).
// jobs carries the shared queue's columns (state, lease_owner, lease_until, progress,
// cancel_requested; shared_queue.hpp, postgres_queue.cpp).
constexpr const char* kVersion1 = R"sql(
CREATE TABLE plants (
  id text PRIMARY KEY,
  body bytea NOT NULL, compressed boolean NOT NULL, bytes bigint NOT NULL);
CREATE TABLE plant_versions (
  plant_id text NOT NULL, version integer NOT NULL,
  body bytea NOT NULL, compressed boolean NOT NULL, bytes bigint NOT NULL,
  PRIMARY KEY (plant_id, version));
CREATE TABLE jobs (
  id text PRIMARY KEY,
  body bytea NOT NULL, compressed boolean NOT NULL, bytes bigint NOT NULL,
  created_at timestamptz NOT NULL DEFAULT now(),
  state text NOT NULL DEFAULT 'queued',
  lease_owner text, lease_until timestamptz,
  progress double precision NOT NULL DEFAULT 0,
  cancel_requested boolean NOT NULL DEFAULT false);
CREATE INDEX jobs_state ON jobs (state, created_at);
CREATE TABLE outcomes (
  job_id text PRIMARY KEY,
  body bytea NOT NULL, compressed boolean NOT NULL, bytes bigint NOT NULL);
-- kind 'full': the C3 result with all series; 'served': as GET /jobs/{id}/result serves it.
CREATE TABLE results (
  job_id text NOT NULL, kind text NOT NULL CHECK (kind IN ('full', 'served')),
  body bytea NOT NULL, compressed boolean NOT NULL, bytes bigint NOT NULL,
  checksum text NOT NULL,
  PRIMARY KEY (job_id, kind));
-- Bodies are deflated by the service already: PostgreSQL's own TOAST compression (pglz)
-- would only spend time on them.
ALTER TABLE plants ALTER COLUMN body SET STORAGE EXTERNAL;
ALTER TABLE plant_versions ALTER COLUMN body SET STORAGE EXTERNAL;
ALTER TABLE jobs ALTER COLUMN body SET STORAGE EXTERNAL;
ALTER TABLE results ALTER COLUMN body SET STORAGE EXTERNAL;
CREATE TABLE measurements (
  job_id text NOT NULL, id text NOT NULL,
  body bytea NOT NULL, compressed boolean NOT NULL, bytes bigint NOT NULL,
  PRIMARY KEY (job_id, id));
ALTER TABLE measurements ALTER COLUMN body SET STORAGE EXTERNAL;
)sql";

// The shared queue of replicas (shared_queue.hpp): a lease is (lease_owner, claims); `finishes`
// counts results written (exactly one per job). Jobs that already have an outcome are finished.
constexpr const char* kVersion2 = R"sql(
ALTER TABLE jobs ADD COLUMN started_ms bigint,
  ADD COLUMN claims integer NOT NULL DEFAULT 0,
  ADD COLUMN finishes integer NOT NULL DEFAULT 0;
UPDATE jobs SET state = 'finished' WHERE id IN (SELECT job_id FROM outcomes);
)sql";

// Index i takes the schema from version i to i + 1. Append; never edit a released one.
constexpr std::array kMigrations{kVersion1, kVersion2};

// Any constant: the key of the advisory lock that serialises migrations ("quell").
constexpr const char* kMigrationLock = "SELECT pg_advisory_xact_lock(1903520108)";

}  // namespace

int latest_schema_version() {
  return static_cast<int>(kMigrations.size());
}

void migrate(Pool& pool) {
  for (;;) {
    bool done = false;
    pool.transaction([&](Connection& db) {
      db.exec(kMigrationLock);
      db.exec(
          "CREATE TABLE IF NOT EXISTS quell_schema_version ("
          "version integer PRIMARY KEY, migrated_at timestamptz NOT NULL DEFAULT now())");
      const Rows rows = db.exec("SELECT coalesce(max(version), 0) FROM quell_schema_version");
      const int version = rows.int4(0, 0);
      if (version > latest_schema_version()) {
        throw StorageError(std::make_error_code(std::errc::io_error),
                           "the database has quell schema version " + std::to_string(version) +
                               ", newer than this build's " +
                               std::to_string(latest_schema_version()) + ": upgrade quell");
      }
      if (version == latest_schema_version()) {
        done = true;
        return;
      }
      db.exec_script(kMigrations[static_cast<std::size_t>(version)]);
      const std::string next = std::to_string(version + 1);
      db.exec("INSERT INTO quell_schema_version (version) VALUES ($1)", {Param::text(next)});
    });
    if (done) return;
  }
}

}  // namespace quell::store::pg
