// The two store backends as test fixtures: each can open its Store again on the same storage
// (a restart) and damage a stored result the way that storage gets damaged.
#pragma once

#include <atomic>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "postgres_cluster.hpp"
#include "quell/store/file_store.hpp"
#include "quell/store/postgres_store.hpp"
#include "server_process.hpp"  // TempDir

namespace quell::testing {

/// One cluster per test process, started on first use (initdb ~2 s), stopped at exit.
inline PostgresCluster& shared_cluster() {
  static PostgresCluster cluster;
  return cluster;
}

class FileBackend {
 public:
  static constexpr const char* kName = "files";
  std::string why_unavailable() const { return ""; }
  std::unique_ptr<store::Store> open() const {
    return std::make_unique<store::FileStore>(dir_.path() / "data");
  }
  /// One digit of results/<id>.json changed: the size stays, the content does not.
  void damage_result(const std::string& id) const {
    const fs::path file = dir_.path() / "data" / "results" / (id + ".json");
    std::fstream stream(file, std::ios::in | std::ios::out | std::ios::binary);
    stream.seekg(0, std::ios::end);
    const auto middle = stream.tellg() / 2;
    stream.seekg(middle);
    const char was = static_cast<char>(stream.get());
    stream.seekp(middle);
    stream.put(was == '1' ? '2' : '1');
  }

 private:
  TempDir dir_;
};

class PostgresBackend {
 public:
  static constexpr const char* kName = "postgresql";
  PostgresBackend() {
    if (!shared_cluster().why_unavailable().empty()) return;
    static std::atomic<int> counter{0};
    database_ = "quell_test_" + std::to_string(counter++);
    uri_ = shared_cluster().create_database(database_);
  }
  std::string why_unavailable() const { return shared_cluster().why_unavailable(); }
  std::unique_ptr<store::Store> open() const {
    return std::make_unique<store::PostgresStore>(uri_, dir_.path() / "result_cache");
  }
  /// One byte of the stored result changed in the database (bit rot below PostgreSQL).
  void damage_result(const std::string& id) const {
    shared_cluster().exec(
        "UPDATE results SET body = set_byte(body, length(body) / 2, "
        "get_byte(body, length(body) / 2) # 1) WHERE job_id = '" +
            id + "' AND kind = 'full'",
        database_);
  }
  const std::string& uri() const { return uri_; }
  const std::string& database() const { return database_; }

 private:
  TempDir dir_;
  std::string database_;
  std::string uri_;
};

}  // namespace quell::testing
