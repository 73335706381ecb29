// A real `quell serve` child process for one test: temp data directory, ephemeral port.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/client/http_client.hpp"

namespace quell::testing {

namespace fs = std::filesystem;

inline const fs::path kServerData = QUELL_SERVER_TEST_DATA_DIR;
inline const fs::path kIntegrationData = QUELL_INTEGRATION_DATA_DIR;
inline const fs::path kSharedTestData = QUELL_TEST_DATA_DIR;
inline const fs::path kSchemaDir = QUELL_SCHEMA_DIR;

std::string read_text(const fs::path& path);

/// A fresh directory under the test temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

class ServerProcess {
 public:
  /// Starts `quell serve --listen 127.0.0.1:0 --data <data> --web-root <empty> args...` and
  /// waits for its "listening on" line. `web_root` empty: a directory without a dashboard.
  /// The program is this build's quell, or $QUELL_TEST_SERVER when set (e.g. a sanitized one).
  ServerProcess(const fs::path& data, std::vector<std::string> args = {});
  /// SIGKILLs the process if it still runs; when the test has failed, prints the end of the
  /// server's standard error.
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  std::uint16_t port() const { return port_; }
  pid_t pid() const { return pid_; }
  bool started() const { return port_ != 0; }
  /// The first line of standard output, or everything when it never started.
  const std::string& banner() const { return banner_; }

  client::Response get(const std::string& target, const client::Headers& headers = {}) const;
  client::Response post(const std::string& target, const std::string& body,
                        const client::Headers& headers = {}) const;
  client::Response del(const std::string& target, const client::Headers& headers = {}) const;
  client::Response request(const std::string& method, const std::string& target,
                           const std::string& body = {}, const client::Headers& headers = {}) const;

  /// Polls GET /api/v1/jobs/{id} until the status is final; returns the last view.
  nlohmann::json wait_for_job(const std::string& id,
                              std::chrono::milliseconds timeout = std::chrono::seconds(60)) const;

  /// Sends `signal` and waits up to `timeout` for the exit; returns the exit status
  /// (128 + signal when killed by one), or nullopt when it is still running.
  std::optional<int> stop(int signal, std::chrono::milliseconds timeout = std::chrono::seconds(20));
  /// Standard error so far (the JSON log lines).
  std::string log() const;

 private:
  pid_t pid_ = -1;
  std::uint16_t port_ = 0;
  std::string banner_;
  fs::path log_path_;
};

/// The tiny one-axis job (201 samples) of tests/server/data.
nlohmann::json tiny_job();

}  // namespace quell::testing
