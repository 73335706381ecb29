// A real PostgreSQL server for one test process: initdb into a fresh temp directory, the
// postmaster as a child (it dies with the test process, PR_SET_PDEATHSIG), listening on
// 127.0.0.1 with a free port and on a Unix socket in that directory only; stopped and removed
// by the destructor. As root it runs as the `postgres` user (runuser), as PostgreSQL refuses
// to run as root; otherwise as the calling user.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace quell::testing {

struct PostgresOptions {
  /// false: fsync=off (tests: a crash of the machine loses the throwaway cluster anyway);
  /// true: PostgreSQL's durable defaults (benchmarks of the store's commit time).
  bool durable = false;
};

class PostgresCluster {
 public:
  /// Nothing when initdb is not installed (why_unavailable() says so); throws
  /// std::runtime_error when it is installed but the cluster does not start.
  explicit PostgresCluster(PostgresOptions options = {});
  ~PostgresCluster();
  PostgresCluster(const PostgresCluster&) = delete;
  PostgresCluster& operator=(const PostgresCluster&) = delete;

  /// Why there is no cluster ("" when there is one): use it as the GTEST_SKIP message.
  const std::string& why_unavailable() const { return why_unavailable_; }
  bool running() const { return pid_ > 0; }

  /// postgresql://postgres@127.0.0.1:<port>/<database>
  std::string uri(const std::string& database = "postgres") const;
  /// A new empty database (one per test keeps tests apart on one cluster); returns its URI.
  std::string create_database(const std::string& name);
  /// Runs `sql` (no result) in `database`; throws std::runtime_error with the server's message.
  void exec(const std::string& sql, const std::string& database = "postgres") const;

  /// Stops the server (fast shutdown: clients are disconnected), keeping its data.
  void stop();
  /// Starts it again on the same port and data.
  void start();

  std::uint16_t port() const { return port_; }

 private:
  std::filesystem::path dir_;  ///< data/ and the Unix socket
  std::string bin_;            ///< the directory of initdb and postgres
  bool as_postgres_user_ = false;
  PostgresOptions options_;
  std::uint16_t port_ = 0;
  pid_t pid_ = -1;
  std::string why_unavailable_;
};

}  // namespace quell::testing
