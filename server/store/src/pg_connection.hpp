// A small libpq layer for PostgresStore: a pool of connections (libpq's PGconn is not safe to
// share between threads; the service calls its store from workers and handlers at once),
// statements with binary parameters and results, and transactions. Every failure throws
// StorageError: unreachable() when the server cannot be reached, no_space_on_device when it
// is out of disk (SQLSTATE 53100), io_error for any other failed statement.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

struct pg_conn;
struct pg_result;

namespace quell::store::pg {

/// One statement parameter: text (ids, numbers as text: the server converts them to the
/// column's type), bytea (sent in binary, as it is) or null. Viewed, not copied: the value
/// must outlive the statement.
struct Param {
  const char* value = nullptr;
  int length = 0;
  bool binary = false;
  static Param text(const std::string& v) { return {v.c_str(), 0, false}; }  // NUL-terminated
  static Param bytes(std::string_view v) { return {v.data(), static_cast<int>(v.size()), true}; }
  static Param none() { return {}; }
};

/// The rows of a statement's answer, columns in binary format.
class Rows {
 public:
  explicit Rows(pg_result* result);
  Rows(Rows&& other) noexcept;
  Rows& operator=(Rows&&) = delete;
  Rows(const Rows&) = delete;
  ~Rows();

  int size() const;
  bool is_null(int row, int column) const;
  /// text, bytea: the bytes as they are.
  std::string_view bytes(int row, int column) const;
  std::int64_t int8(int row, int column) const;  ///< a bigint column
  std::int32_t int4(int row, int column) const;  ///< an integer column
  bool boolean(int row, int column) const;

 private:
  pg_result* result_;
};

/// One open connection; used by one thread at a time (Pool hands it out).
class Connection {
 public:
  explicit Connection(const std::string& uri);
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  ~Connection();

  /// Runs `sql` ($1, $2... for params) and returns its rows (none for commands).
  Rows exec(const char* sql, const std::vector<Param>& params = {});
  /// Runs several ;-separated statements without parameters (a migration).
  void exec_script(const char* sql);
  bool broken() const;

 private:
  /// Throws the StorageError for a statement that did not succeed.
  [[noreturn]] void fail(pg_result* result) const;

  pg_conn* conn_;
};

class Pool {
 public:
  /// Opens one connection now, so that a wrong URI or a server that is down is reported at
  /// start-up (StorageError, unreachable()).
  explicit Pool(std::string uri);

  /// Runs `work` on a connection of the pool inside BEGIN ... COMMIT (COMMIT returns once the
  /// transaction is durable: synchronous_commit). A connection found broken (the server
  /// restarted) is dropped and `work` runs once more on a new one: every write of the store
  /// is an upsert or a delete, so running it twice is harmless.
  void transaction(const std::function<void(Connection&)>& work);
  /// Runs `work` on a connection without a transaction (single statements, reads).
  void run(const std::function<void(Connection&)>& work);

 private:
  std::unique_ptr<Connection> acquire();
  void release(std::unique_ptr<Connection> connection);
  void rollback_and_release(std::unique_ptr<Connection> connection);
  void with_retry(const std::function<void(Connection&)>& work);

  const std::string uri_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<Connection>> idle_;
};

}  // namespace quell::store::pg
