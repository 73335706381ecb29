#include "quell/store/postgres_store.hpp"

#include <stdexcept>
#include <system_error>

#include "checksum.hpp"
#include "compression.hpp"
#include "pg_body.hpp"
#include "pg_connection.hpp"
#include "pg_schema.hpp"
#include "quell/store/atomic_file.hpp"

namespace quell::store {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using pg::checked;
using pg::Connection;
using pg::json_at;
using pg::Param;
using pg::put_body;
using pg::Rows;
using pg::text_at;

// Parses each row's body (from `column`) into `out`; a body that does not parse is a warning.
void collect(const Rows& rows, int column, const char* what, std::vector<json>& out,
             std::vector<std::string>& warnings) {
  for (int row = 0; row < rows.size(); ++row) {
    try {
      out.push_back(json_at(rows, row, column));
    } catch (const std::exception& error) {
      warnings.push_back(std::string("cannot read ") + what + " " +
                         std::string(rows.bytes(row, 0)) + ": " + error.what());
    }
  }
}

const char* kind_of(bool served) {
  return served ? "served" : "full";
}

}  // namespace

PostgresStore::PostgresStore(const std::string& uri, fs::path cache_dir)
    : pool_(std::make_unique<pg::Pool>(uri)), cache_dir_(std::move(cache_dir)) {
  pg::migrate(*pool_);
  // Files of an earlier process may be of results deleted since: never served.
  std::error_code ignored;
  fs::remove_all(cache_dir_, ignored);
  create_directory_durably(cache_dir_, false);
}

PostgresStore::~PostgresStore() = default;

LoadedState PostgresStore::load() const {
  LoadedState state;
  pool_->transaction([&](Connection& db) {
    state = LoadedState{};                                                  // a retry starts over
    db.exec("SET TRANSACTION ISOLATION LEVEL REPEATABLE READ, READ ONLY");  // one snapshot
    collect(db.exec("SELECT id, body, compressed, bytes FROM plants ORDER BY id"), 1, "plant",
            state.plants, state.warnings);
    // As in the file store: finished only when the outcome parses and the result it names
    // has the recorded size; otherwise the job runs again from its record.
    const Rows outcomes = db.exec(
        "SELECT o.job_id, o.body, o.compressed, o.bytes, r.bytes FROM outcomes o "
        "LEFT JOIN results r ON r.job_id = o.job_id AND r.kind = 'full' ORDER BY o.job_id");
    std::string finished = "{";
    for (int row = 0; row < outcomes.size(); ++row) {
      const std::string id(outcomes.bytes(row, 0));
      json outcome;
      try {
        outcome = json_at(outcomes, row, 1);
      } catch (const std::exception& error) {
        state.warnings.push_back("cannot read the outcome of job " + id + ": " + error.what());
      }
      if (!outcome.is_object()) {
        state.warnings.push_back("the outcome of job " + id + " is damaged: it runs again");
        ++state.damaged_outcomes;
        continue;
      }
      if (outcome.value("result_available", false) && outcome.contains("result_bytes")) {
        const bool missing = outcomes.is_null(row, 4);
        if (missing || static_cast<std::uint64_t>(outcomes.int8(row, 4)) !=
                           outcome.at("result_bytes").get<std::uint64_t>()) {
          state.warnings.push_back("the result of job " + id + " is damaged (" +
                                   (missing ? "missing" : "truncated") + "): it runs again");
          ++state.damaged_results;
          continue;
        }
      }
      finished += (finished.size() > 1 ? "," : "") + checked(id);
      state.outcomes.push_back(std::move(outcome));
    }
    finished += "}";
    collect(db.exec("SELECT id, body, compressed, bytes FROM jobs "
                    "WHERE NOT (id = ANY ($1::text[])) ORDER BY created_at, id",
                    {Param::text(finished)}),
            1, "job", state.pending, state.warnings);
    // Versions of a plant that is gone are left from an interrupted DELETE: ignored.
    collect(db.exec("SELECT v.plant_id, v.body, v.compressed, v.bytes FROM plant_versions v "
                    "JOIN plants p ON p.id = v.plant_id ORDER BY v.plant_id, v.version"),
            1, "a version of plant", state.plant_versions, state.warnings);
    collect(db.exec("SELECT job_id, body, compressed, bytes FROM measurements "
                    "ORDER BY job_id, id"),
            1, "a measurement of job", state.measurements, state.warnings);
  });
  return state;
}

void PostgresStore::put_plant(const std::string& id, const json& record) const {
  pool_->run([&](Connection& db) {
    put_body(db,
             "INSERT INTO plants (id, body, compressed, bytes) VALUES ($1, $2, $3, $4) "
             "ON CONFLICT (id) DO UPDATE SET body = $2, compressed = $3, bytes = $4",
             {Param::text(checked(id))}, record.dump());
  });
}

void PostgresStore::remove_plant(const std::string& id) const {
  pool_->transaction([&](Connection& db) {
    db.exec("DELETE FROM plants WHERE id = $1", {Param::text(checked(id))});
    db.exec("DELETE FROM plant_versions WHERE plant_id = $1", {Param::text(id)});
  });
}

void PostgresStore::put_plant_version(const std::string& id, int version,
                                      const json& record) const {
  const std::string number = std::to_string(version);
  pool_->run([&](Connection& db) {
    put_body(db,
             "INSERT INTO plant_versions (plant_id, version, body, compressed, bytes) "
             "VALUES ($1, $2, $3, $4, $5) ON CONFLICT (plant_id, version) "
             "DO UPDATE SET body = $3, compressed = $4, bytes = $5",
             {Param::text(checked(id)), Param::text(number)}, record.dump());
  });
}

void PostgresStore::remove_plant_versions(const std::string& id) const {
  pool_->run([&](Connection& db) {
    db.exec("DELETE FROM plant_versions WHERE plant_id = $1", {Param::text(checked(id))});
  });
}

void PostgresStore::put_measurement(const std::string& job_id, const std::string& measurement_id,
                                    const json& record) const {
  const std::string text = record.dump(-1, ' ', false, json::error_handler_t::replace);
  pool_->run([&](Connection& db) {
    put_body(db,
             "INSERT INTO measurements (job_id, id, body, compressed, bytes) "
             "VALUES ($1, $2, $3, $4, $5) ON CONFLICT (job_id, id) "
             "DO UPDATE SET body = $3, compressed = $4, bytes = $5",
             {Param::text(checked(job_id)), Param::text(checked(measurement_id))}, text);
  });
}

std::optional<json> PostgresStore::load_measurement(const std::string& job_id,
                                                    const std::string& measurement_id) const {
  if (!is_safe_id(measurement_id)) return std::nullopt;
  std::optional<json> record;
  pool_->run([&](Connection& db) {
    const Rows rows =
        db.exec("SELECT body, compressed, bytes FROM measurements WHERE job_id = $1 AND id = $2",
                {Param::text(checked(job_id)), Param::text(measurement_id)});
    if (rows.size() == 1) record = json_at(rows, 0, 0);
  });
  return record;
}

void PostgresStore::put_job(const std::string& id, const json& record) const {
  pool_->run([&](Connection& db) {
    put_body(db,
             "INSERT INTO jobs (id, body, compressed, bytes) VALUES ($1, $2, $3, $4) "
             "ON CONFLICT (id) DO UPDATE SET body = $2, compressed = $3, bytes = $4",
             {Param::text(checked(id))}, record.dump());
  });
}

std::optional<json> PostgresStore::load_job(const std::string& id) const {
  std::optional<json> record;
  pool_->run([&](Connection& db) {
    const Rows rows = db.exec("SELECT body, compressed, bytes FROM jobs WHERE id = $1",
                              {Param::text(checked(id))});
    if (rows.size() == 1) record = json_at(rows, 0, 0);
  });
  return record;
}

std::string PostgresStore::put_finished(const std::string& id,
                                        const std::optional<std::string>& result_json,
                                        const json& outcome) const {
  json stored = outcome;
  std::string checksum;
  if (result_json) {
    checksum = checksum_of(*result_json);
    stored["result_bytes"] = result_json->size();
    stored["result_checksum"] = checksum;
  }
  const std::string outcome_text = stored.dump();
  // One transaction: the outcome never points at a result that is not there.
  pool_->transaction([&](Connection& db) {
    if (result_json) {
      put_body(db,
               "INSERT INTO results (job_id, kind, checksum, body, compressed, bytes) "
               "VALUES ($1, 'full', $2, $3, $4, $5) ON CONFLICT (job_id, kind) "
               "DO UPDATE SET checksum = $2, body = $3, compressed = $4, bytes = $5",
               {Param::text(checked(id)), Param::text(checksum)}, *result_json);
    }
    put_body(db,
             "INSERT INTO outcomes (job_id, body, compressed, bytes) VALUES ($1, $2, $3, $4) "
             "ON CONFLICT (job_id) DO UPDATE SET body = $2, compressed = $3, bytes = $4",
             {Param::text(checked(id))}, outcome_text);
  });
  std::error_code ignored;
  fs::remove(cache_file(id, false), ignored);
  return checksum;
}

std::string PostgresStore::put_served_result(const std::string& id, const std::string& text) const {
  const std::string checksum = checksum_of(text);
  pool_->run([&](Connection& db) {
    put_body(db,
             "INSERT INTO results (job_id, kind, checksum, body, compressed, bytes) "
             "VALUES ($1, 'served', $2, $3, $4, $5) ON CONFLICT (job_id, kind) "
             "DO UPDATE SET checksum = $2, body = $3, compressed = $4, bytes = $5",
             {Param::text(checked(id)), Param::text(checksum)}, text);
  });
  std::error_code ignored;
  fs::remove(cache_file(id, true), ignored);
  return checksum;
}

std::optional<std::string> PostgresStore::read_result(const std::string& id, const char* kind,
                                                      const std::string& expected_checksum) const {
  std::optional<std::string> text;
  const std::string kind_text = kind;
  bool damaged = false;
  pool_->run([&](Connection& db) {
    const Rows rows =
        db.exec("SELECT body, compressed, bytes FROM results WHERE job_id = $1 AND kind = $2",
                {Param::text(checked(id)), Param::text(kind_text)});
    if (rows.size() != 1) return;
    try {
      text = text_at(rows, 0, 0);
    } catch (const DamagedFile&) {
      damaged = true;  // does not inflate: as a checksum mismatch
    }
  });
  if (!expected_checksum.empty() &&
      (damaged || (text && checksum_of(*text) != expected_checksum))) {
    // Its outcome goes, so that the next start runs the job again instead of serving this.
    pool_->run([&](Connection& db) {
      db.exec("DELETE FROM outcomes WHERE job_id = $1", {Param::text(id)});
    });
    throw DamagedFile("the stored result of job " + id + " does not match its checksum");
  }
  if (damaged) throw DamagedFile("the stored result of job " + id + " is damaged");
  return text;
}

std::optional<std::string> PostgresStore::load_result(const std::string& id,
                                                      const std::string& expected_checksum) const {
  return read_result(id, kind_of(false), expected_checksum);
}

fs::path PostgresStore::cache_file(const std::string& id, bool served) const {
  return cache_dir_ / (checked(id) + "." + kind_of(served) + ".json");
}

std::optional<fs::path> PostgresStore::result_file(const std::string& id, bool served,
                                                   const std::string& expected_checksum) const {
  const fs::path path = cache_file(id, served);
  std::error_code error;
  if (expected_checksum.empty() && fs::exists(path, error)) return path;
  const auto text = read_result(id, kind_of(served), expected_checksum);
  if (!text) return std::nullopt;
  // Not fsynced: the database has it; a lost cache file is written again.
  write_file_atomically(path, *text, false);
  return path;
}

std::uint64_t PostgresStore::finished_bytes(const std::string& id) const {
  std::uint64_t bytes = 0;
  pool_->run([&](Connection& db) {
    const Rows rows = db.exec(
        "SELECT ((SELECT coalesce(sum(bytes), 0) FROM jobs WHERE id = $1) + "
        "(SELECT coalesce(sum(bytes), 0) FROM outcomes WHERE job_id = $1) + "
        "(SELECT coalesce(sum(bytes), 0) FROM results WHERE job_id = $1))::bigint",
        {Param::text(checked(id))});
    bytes = static_cast<std::uint64_t>(rows.int8(0, 0));
  });
  return bytes;
}

void PostgresStore::remove_finished(const std::string& id) const {
  pool_->transaction([&](Connection& db) {
    const std::vector<Param> key{Param::text(checked(id))};
    db.exec("DELETE FROM jobs WHERE id = $1", key);
    db.exec("DELETE FROM outcomes WHERE job_id = $1", key);
    db.exec("DELETE FROM results WHERE job_id = $1", key);
    db.exec("DELETE FROM measurements WHERE job_id = $1", key);
  });
  std::error_code ignored;
  fs::remove(cache_file(id, false), ignored);
  fs::remove(cache_file(id, true), ignored);
}

}  // namespace quell::store
