#include "pg_connection.hpp"

#include <libpq-fe.h>

#include <cstring>
#include <system_error>

#include "quell/store/atomic_file.hpp"

namespace quell::store::pg {
namespace {

// Messages of libpq end with a newline; the log line should not.
std::string trimmed(const char* message) {
  std::string text = message ? message : "";
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  return text;
}

[[noreturn]] void throw_unreachable(const std::string& message) {
  throw StorageError(std::make_error_code(std::errc::not_connected),
                     "cannot reach PostgreSQL: " + message);
}

std::uint64_t big_endian(const char* data, int size) {
  std::uint64_t value = 0;
  for (int i = 0; i < size; ++i) value = (value << 8) | static_cast<unsigned char>(data[i]);
  return value;
}

}  // namespace

Rows::Rows(pg_result* result) : result_(result) {}
Rows::Rows(Rows&& other) noexcept : result_(other.result_) {
  other.result_ = nullptr;
}
Rows::~Rows() {
  if (result_) PQclear(result_);
}

int Rows::size() const {
  return PQntuples(result_);
}
bool Rows::is_null(int row, int column) const {
  return PQgetisnull(result_, row, column) != 0;
}

std::string_view Rows::bytes(int row, int column) const {
  return {PQgetvalue(result_, row, column),
          static_cast<std::size_t>(PQgetlength(result_, row, column))};
}

std::int64_t Rows::int8(int row, int column) const {
  return static_cast<std::int64_t>(big_endian(PQgetvalue(result_, row, column), 8));
}

std::int32_t Rows::int4(int row, int column) const {
  return static_cast<std::int32_t>(big_endian(PQgetvalue(result_, row, column), 4));
}

bool Rows::boolean(int row, int column) const {
  return PQgetvalue(result_, row, column)[0] != 0;
}

Connection::Connection(const std::string& uri) : conn_(PQconnectdb(uri.c_str())) {
  if (!conn_ || PQstatus(conn_) != CONNECTION_OK) {
    const std::string message = trimmed(conn_ ? PQerrorMessage(conn_) : "out of memory");
    if (conn_) PQfinish(conn_);
    throw_unreachable(message);
  }
  // Notices (e.g. "relation already exists, skipping") are not the service's log lines.
  PQsetNoticeProcessor(
      conn_, [](void*, const char*) {}, nullptr);
}

Connection::~Connection() {
  PQfinish(conn_);
}

bool Connection::broken() const {
  return PQstatus(conn_) != CONNECTION_OK;
}

Rows Connection::exec(const char* sql, const std::vector<Param>& params) {
  std::vector<const char*> values;
  std::vector<int> lengths;
  std::vector<int> formats;
  for (const Param& param : params) {
    values.push_back(param.value);
    lengths.push_back(param.length);
    formats.push_back(param.binary ? 1 : 0);
  }
  pg_result* result =
      PQexecParams(conn_, sql, static_cast<int>(params.size()), nullptr, values.data(),
                   lengths.data(), formats.data(), /*resultFormat=*/1);
  Rows rows(result);  // cleared on every way out
  const ExecStatusType status = result ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK) return rows;
  fail(result);
}

void Connection::exec_script(const char* sql) {
  pg_result* result = PQexec(conn_, sql);
  const Rows rows(result);
  const ExecStatusType status = result ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) fail(result);
}

void Connection::fail(pg_result* result) const {
  if (broken()) throw_unreachable(trimmed(PQerrorMessage(conn_)));
  const char* state = result ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  const auto code = state && std::strcmp(state, "53100") == 0
                        ? std::make_error_code(std::errc::no_space_on_device)
                        : std::make_error_code(std::errc::io_error);
  throw StorageError(code, "PostgreSQL statement failed: " + trimmed(PQerrorMessage(conn_)));
}

Pool::Pool(std::string uri) : uri_(std::move(uri)) {
  release(acquire());
}

std::unique_ptr<Connection> Pool::acquire() {
  {
    const std::lock_guard lock(mutex_);
    if (!idle_.empty()) {
      auto connection = std::move(idle_.back());
      idle_.pop_back();
      return connection;
    }
  }
  return std::make_unique<Connection>(uri_);  // outside the lock: connecting takes a while
}

void Pool::release(std::unique_ptr<Connection> connection) {
  if (connection->broken()) return;
  const std::lock_guard lock(mutex_);
  idle_.push_back(std::move(connection));
}

void Pool::with_retry(const std::function<void(Connection&)>& work) {
  for (int attempt = 0;; ++attempt) {
    auto connection = acquire();
    try {
      work(*connection);
    } catch (const StorageError& error) {
      // A pooled connection may have died with a server restart; a new one may work.
      if (error.unreachable() && attempt == 0) continue;
      rollback_and_release(std::move(connection));
      throw;
    } catch (...) {
      rollback_and_release(std::move(connection));
      throw;
    }
    release(std::move(connection));
    return;
  }
}

void Pool::rollback_and_release(std::unique_ptr<Connection> connection) {
  if (connection->broken()) return;
  try {
    connection->exec("ROLLBACK");  // only a warning outside a transaction
  } catch (const StorageError&) {
    return;  // not reused
  }
  release(std::move(connection));
}

void Pool::transaction(const std::function<void(Connection&)>& work) {
  with_retry([&](Connection& connection) {
    connection.exec("BEGIN");
    work(connection);
    connection.exec("COMMIT");
  });
}

void Pool::run(const std::function<void(Connection&)>& work) {
  with_retry(work);
}

}  // namespace quell::store::pg
