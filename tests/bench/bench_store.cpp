// Store time per job on both backends (issue 19: goal <= 2 ms per job on PostgreSQL): what a
// job costs the store from its acceptance to its result being read back, with the seed job's
// real result (`quell compensate`, all series, ~0.5 MB, and as GET /result serves it):
// put_job -> put_served_result -> put_finished -> load_result (checked). Durable, as in the
// service: fsync on for the files, PostgreSQL with its default fsync and synchronous_commit.
#include <benchmark/benchmark.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "postgres_cluster.hpp"
#include "quell/store/file_store.hpp"
#include "quell/store/postgres_store.hpp"
#include "run_program.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_text(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

struct SeedJob {
  json record;         ///< as the service stores it: the C2 body and a few fields beside it
  std::string full;    ///< the C3 result with all series
  std::string served;  ///< the result as GET /result serves it
};

// `path`'s job with its result; computed once per job file.
SeedJob make_job(const std::string& path) {
  {
    SeedJob out;
    out.record = {{"id", "seed"}, {"created_ms", 1}, {"body", json::parse(read_text(path))}};
    const auto full =
        quell::testing::run_program(QUELL_CLI_PATH, {"compensate", path, "--all-series"});
    const auto served = quell::testing::run_program(QUELL_CLI_PATH, {"compensate", path});
    if (full.exit_code != 0 || served.exit_code != 0)
      throw std::runtime_error("quell compensate failed");
    out.full = full.out;
    out.served = served.out;
    return out;
  }
}

const SeedJob& job_of(const std::string& which) {
  static const SeedJob seed = make_job(QUELL_SEED_JOB);
  static const SeedJob tiny = make_job(QUELL_TINY_JOB);
  return which == "seed" ? seed : tiny;
}

void run_jobs(benchmark::State& state, const quell::store::Store& store, const SeedJob& job) {
  static std::atomic<int> counter{0};
  for (auto _ : state) {
    const std::string id = "job" + std::to_string(counter++);
    store.put_job(id, job.record);
    const std::string served = store.put_served_result(id, job.served);
    const std::string checksum = store.put_finished(id, job.full,
                                                    {{"id", id},
                                                     {"status", "succeeded"},
                                                     {"result_available", true},
                                                     {"served_checksum", served}});
    benchmark::DoNotOptimize(store.load_result(id, checksum));
  }
  state.counters["result_bytes"] = static_cast<double>(job.full.size());
  state.counters["served_bytes"] = static_cast<double>(job.served.size());
}

void BM_StorePerJob_Files(benchmark::State& state, const char* which) {
  const fs::path dir =
      fs::temp_directory_path() / ("quell_bench_store_" + std::to_string(getpid()));
  {
    const quell::store::FileStore store(dir);
    run_jobs(state, store, job_of(which));
  }
  fs::remove_all(dir);
}

void BM_StorePerJob_Postgres(benchmark::State& state, const char* which) {
  quell::testing::PostgresCluster cluster({.durable = true});
  if (!cluster.why_unavailable().empty()) {
    state.SkipWithError(cluster.why_unavailable().c_str());
    return;
  }
  const fs::path cache =
      fs::temp_directory_path() / ("quell_bench_cache_" + std::to_string(getpid()));
  {
    const quell::store::PostgresStore store(cluster.uri(), cache);
    run_jobs(state, store, job_of(which));
  }
  fs::remove_all(cache);
}

}  // namespace

// The seed job (two results of ~1.6 and ~0.8 MB) and tests/server/data/tiny_valid_job.json
// (201 samples: what a job costs the store beyond its bytes).
BENCHMARK_CAPTURE(BM_StorePerJob_Files, seed, "seed")->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK_CAPTURE(BM_StorePerJob_Postgres, seed, "seed")->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK_CAPTURE(BM_StorePerJob_Files, tiny, "tiny")->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK_CAPTURE(BM_StorePerJob_Postgres, tiny, "tiny")->Unit(benchmark::kMillisecond)->MinTime(2);
BENCHMARK_MAIN();
