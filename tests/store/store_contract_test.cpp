// The store's contract (quell/store/store.hpp), one suite run against both backends: what the
// service relies on at start-up (load), when a job finishes (put_served_result, put_finished),
// when a result is read (checksums) and when a job is deleted. The service-level storage
// tests (tests/integration/storage_test.cpp) damage files; here each backend damages its own
// storage (store_backends.hpp).
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "store_backends.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;

// FNV-1a 64 as published (Fowler, Noll, Vo: offset basis 0xcbf29ce484222325, prime
// 0x100000001b3), written here apart from the store's: the checksum both backends report.
std::string fnv1a64(const std::string& text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (unsigned char c : text) hash = (hash ^ c) * 0x100000001b3ULL;
  char out[32];
  std::snprintf(out, sizeof out, "fnv1a64:%016llx", static_cast<unsigned long long>(hash));
  return out;
}

std::string file_text(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

json job_record(const std::string& id, std::int64_t created_ms) {
  return {{"id", id}, {"created_ms", created_ms}, {"body", {{"axes", json::array()}}}};
}

json outcome_of(const std::string& id) {
  return {{"id", id}, {"status", "succeeded"}, {"result_available", true}, {"created_ms", 1}};
}

// A result of `samples` numbers: large ones are stored deflated by PostgresStore.
std::string result_text(const std::string& id, int samples) {
  json command = json::array();
  for (int k = 0; k < samples; ++k) command.push_back(0.001 * k * k - 0.5 * k);
  return json{{"job_id", id}, {"note", "µm ≤ 1"}, {"axes", {{{"command", command}}}}}.dump();
}

template <typename Backend>
class StoreContract : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = backend_.why_unavailable(); !why.empty()) GTEST_SKIP() << why;
    store_ = backend_.open();
  }
  /// A new Store on the same storage, as after a restart of the service.
  void restart() {
    store_.reset();
    store_ = backend_.open();
  }
  /// put_job, put_served_result, put_finished, as a worker finishes a job; the result's checksum.
  std::string finish(const std::string& id, const std::string& result) {
    store_->put_job(id, job_record(id, 1));
    const std::string served = store_->put_served_result(id, "served " + result);
    json outcome = outcome_of(id);
    outcome["served_checksum"] = served;
    return store_->put_finished(id, result, outcome);
  }

  Backend backend_;
  std::unique_ptr<store::Store> store_;
};

using Backends = ::testing::Types<FileBackend, PostgresBackend>;
struct BackendName {
  template <typename T>
  static std::string GetName(int) {
    return T::kName;
  }
};
TYPED_TEST_SUITE(StoreContract, Backends, BackendName);

TYPED_TEST(StoreContract, EmptyStoreLoadsNothing) {
  const store::LoadedState state = this->store_->load();
  EXPECT_TRUE(state.plants.empty());
  EXPECT_TRUE(state.outcomes.empty());
  EXPECT_TRUE(state.pending.empty());
  EXPECT_TRUE(state.warnings.empty());
}

TYPED_TEST(StoreContract, PlantsAndVersionsSurviveARestart) {
  const json model = {{"type", "modal"}, {"modes", json::array({1.5, 2.5})}};
  this->store_->put_plant("a", {{"id", "a"}, {"model", model}});
  this->store_->put_plant("b", {{"id", "b"}, {"model", model}});
  this->store_->put_plant_version("a", 2, {{"id", "a"}, {"version", 2}});
  this->store_->put_plant_version("b", 2, {{"id", "b"}, {"version", 2}});
  this->store_->remove_plant("b");
  this->store_->put_plant("a", {{"id", "a"}, {"model", model}, {"name", "renamed"}});
  this->restart();
  const store::LoadedState state = this->store_->load();
  ASSERT_EQ(state.plants.size(), 1u);
  EXPECT_EQ(state.plants[0]["name"], "renamed");  // the last put wins
  EXPECT_EQ(state.plants[0]["model"], model);
  ASSERT_EQ(state.plant_versions.size(), 1u);
  EXPECT_EQ(state.plant_versions[0], (json{{"id", "a"}, {"version", 2}}));
  this->store_->remove_plant_versions("a");
  EXPECT_TRUE(this->store_->load().plant_versions.empty());
  EXPECT_EQ(this->store_->load().plants.size(), 1u);
}

TYPED_TEST(StoreContract, JobsWithoutOutcomeArePendingAfterARestart) {
  this->store_->put_job("queued", job_record("queued", 5));
  const std::string checksum = this->finish("done", result_text("done", 10));
  this->restart();
  const store::LoadedState state = this->store_->load();
  ASSERT_EQ(state.pending.size(), 1u);
  EXPECT_EQ(state.pending[0], job_record("queued", 5));
  ASSERT_EQ(state.outcomes.size(), 1u);
  EXPECT_EQ(state.outcomes[0]["id"], "done");
  EXPECT_EQ(state.outcomes[0]["result_checksum"], checksum);
  EXPECT_EQ(state.outcomes[0]["result_bytes"], result_text("done", 10).size());
  EXPECT_EQ(*this->store_->load_job("queued"), job_record("queued", 5));
  EXPECT_FALSE(this->store_->load_job("unknown").has_value());
}

TYPED_TEST(StoreContract, ResultsComeBackBitForBitWithTheirChecksums) {
  // 20,000 samples (~400 KB): above PostgresStore's compression threshold.
  for (const int samples : {10, 20'000}) {
    const std::string id = "r" + std::to_string(samples);
    const std::string result = result_text(id, samples);
    const std::string checksum = this->finish(id, result);
    EXPECT_EQ(checksum, fnv1a64(result)) << samples;
    this->restart();
    EXPECT_EQ(*this->store_->load_result(id, checksum), result) << samples;
    const auto full = this->store_->result_file(id, false, checksum);
    ASSERT_TRUE(full.has_value()) << samples;
    EXPECT_EQ(file_text(*full), result) << samples;
    const auto served = this->store_->result_file(id, true, fnv1a64("served " + result));
    ASSERT_TRUE(served.has_value()) << samples;
    EXPECT_EQ(file_text(*served), "served " + result) << samples;
    // Unchecked (as GET /result streams after the first, checked read): the same file.
    EXPECT_EQ(file_text(*this->store_->result_file(id, true, "")), "served " + result);
  }
  EXPECT_FALSE(this->store_->result_file("missing", true, "").has_value());
  EXPECT_FALSE(this->store_->load_result("missing", "").has_value());
}

TYPED_TEST(StoreContract, DamagedResultIsRefusedAndItsJobRunsAgain) {
  for (const int samples : {10, 20'000}) {  // stored as it is, and deflated
    const std::string id = "d" + std::to_string(samples);
    const std::string checksum = this->finish(id, result_text(id, samples));
    this->backend_.damage_result(id);
    EXPECT_THROW(this->store_->load_result(id, checksum), store::DamagedFile) << samples;
    this->restart();
    // Its outcome is gone: the next start runs it again from its record.
    const store::LoadedState state = this->store_->load();
    EXPECT_TRUE(state.outcomes.empty()) << samples;
    ASSERT_EQ(state.pending.size(), 1u) << samples;
    EXPECT_EQ(state.pending[0]["id"], id);
    this->store_->remove_finished(id);
  }
}

TYPED_TEST(StoreContract, DamagedResultFileIsRefusedWhenChecked) {
  const std::string checksum = this->finish("f", result_text("f", 50));
  this->backend_.damage_result("f");
  EXPECT_THROW(this->store_->result_file("f", false, checksum), store::DamagedFile);
  EXPECT_TRUE(this->store_->load().outcomes.empty());
}

TYPED_TEST(StoreContract, FinishedBytesCountRecordOutcomeAndResults) {
  const std::string result = result_text("b", 20'000);
  const std::string checksum = this->finish("b", result);
  json stored = outcome_of("b");
  stored["served_checksum"] = fnv1a64("served " + result);
  stored["result_bytes"] = result.size();
  stored["result_checksum"] = checksum;
  // Text sizes, not compressed ones: retention limits mean the same with either backend.
  const std::uint64_t expected = job_record("b", 1).dump().size() + stored.dump().size() +
                                 result.size() + ("served " + result).size();
  EXPECT_EQ(this->store_->finished_bytes("b"), expected);
  EXPECT_EQ(this->store_->finished_bytes("none"), 0u);
}

TYPED_TEST(StoreContract, FailedJobWithoutResultIsFinished) {
  this->store_->put_job("x", job_record("x", 1));
  const json outcome = {{"id", "x"}, {"status", "failed"}, {"result_available", false}};
  EXPECT_EQ(this->store_->put_finished("x", std::nullopt, outcome), "");
  this->restart();
  const store::LoadedState state = this->store_->load();
  ASSERT_EQ(state.outcomes.size(), 1u);
  EXPECT_EQ(state.outcomes[0], outcome);
  EXPECT_TRUE(state.pending.empty());
}

TYPED_TEST(StoreContract, MeasurementsAreKeptUntilTheirJobIsRemoved) {
  this->finish("m", result_text("m", 10));
  json series = json::array();
  for (int k = 0; k < 30'000; ++k) series.push_back(1e-6 * k);  // deflated in PostgreSQL
  const json record = {{"id", "m1"}, {"job_id", "m"}, {"axes", {{{"output", series}}}}};
  this->store_->put_measurement("m", "m1", record);
  this->restart();
  EXPECT_EQ(*this->store_->load_measurement("m", "m1"), record);
  EXPECT_FALSE(this->store_->load_measurement("m", "m2").has_value());
  ASSERT_EQ(this->store_->load().measurements.size(), 1u);
  EXPECT_EQ(this->store_->load().measurements[0], record);
  this->store_->remove_finished("m");
  const store::LoadedState state = this->store_->load();
  EXPECT_TRUE(state.measurements.empty());
  EXPECT_TRUE(state.outcomes.empty());
  EXPECT_TRUE(state.pending.empty());
  EXPECT_FALSE(this->store_->load_job("m").has_value());
  EXPECT_FALSE(this->store_->load_result("m", "").has_value());
  EXPECT_EQ(this->store_->finished_bytes("m"), 0u);
}

TYPED_TEST(StoreContract, UnsafeIdsAreRefused) {
  EXPECT_THROW(this->store_->put_job("../x", job_record("x", 1)), std::invalid_argument);
  EXPECT_THROW(this->store_->put_plant("a/b", json::object()), std::invalid_argument);
  EXPECT_FALSE(store::Store::is_safe_id(std::string(65, 'a')));
  EXPECT_TRUE(store::Store::is_safe_id("Job_1-x"));
}

}  // namespace
}  // namespace quell::testing
