// What only the PostgreSQL backend has: a schema it creates and migrates itself, and a server
// that can be unreachable (StorageError::unreachable(), which the service answers with 503).
#include <gtest/gtest.h>

#include "store_backends.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;

class PostgresStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = backend_.why_unavailable(); !why.empty()) GTEST_SKIP() << why;
  }
  PostgresBackend backend_;
};

TEST_F(PostgresStoreTest, CreatesItsSchemaOnceAndRefusesANewerOne) {
  backend_.open();
  backend_.open();  // a second start migrates nothing (and does not fail on existing tables)
  // Versions 1 and 2 (the shared queue's counters) were applied exactly once each.
  shared_cluster().exec(
      "DO $$ BEGIN IF (SELECT count(*) FROM quell_schema_version) <> 2 OR "
      "(SELECT max(version) FROM quell_schema_version) <> 2 THEN "
      "RAISE EXCEPTION 'schema versions are wrong'; END IF; END $$",
      backend_.database());
  // The columns of the shared queue are there (server/README.md).
  shared_cluster().exec(
      "SELECT state, lease_owner, lease_until, progress, cancel_requested, started_ms, claims, "
      "finishes FROM jobs",
      backend_.database());
  shared_cluster().exec("INSERT INTO quell_schema_version (version) VALUES (99)",
                        backend_.database());
  try {
    backend_.open();
    FAIL() << "a database of a newer quell was opened";
  } catch (const store::StorageError& error) {
    EXPECT_NE(std::string(error.what()).find("newer than this build"), std::string::npos)
        << error.what();
    EXPECT_FALSE(error.unreachable());
  }
}

TEST_F(PostgresStoreTest, ServerDownIsUnreachableAndWritesWorkOnceItIsBack) {
  const auto store = backend_.open();
  store->put_job("before", {{"id", "before"}});
  shared_cluster().stop();
  try {
    store->put_job("during", {{"id", "during"}});
    FAIL() << "a write succeeded without a server";
  } catch (const store::StorageError& error) {
    EXPECT_TRUE(error.unreachable()) << error.what();
    EXPECT_EQ(error.reason(), "the store is unreachable");  // what clients are told
  }
  shared_cluster().start();
  // The pooled connection died with the server; the store reconnects by itself.
  store->put_job("after", {{"id", "after"}});
  const store::LoadedState state = store->load();
  ASSERT_EQ(state.pending.size(), 2u);
  EXPECT_FALSE(store->load_job("during").has_value());
  EXPECT_TRUE(store->load_job("before").has_value());
}

TEST_F(PostgresStoreTest, WrongAddressIsUnreachableAtStart) {
  try {
    store::PostgresStore store("postgresql://postgres@127.0.0.1:1/none", "/tmp/unused-cache");
    FAIL() << "connected to port 1";
  } catch (const store::StorageError& error) {
    EXPECT_TRUE(error.unreachable()) << error.what();
  }
}

TEST_F(PostgresStoreTest, LargeBodiesAreStoredDeflated) {
  const auto store = backend_.open();
  json series = json::array();
  for (int k = 0; k < 50'000; ++k) series.push_back(k % 100);
  const json record = {{"id", "big"}, {"series", series}};
  store->put_job("big", record);
  store->put_job("small", {{"id", "small"}});
  EXPECT_EQ(*store->load_job("big"), record);
  // A compressed body and the length of its text; the small one as it is.
  shared_cluster().exec(
      "DO $$ BEGIN IF NOT (SELECT compressed AND length(body) < bytes / 3 FROM jobs "
      "WHERE id = 'big') OR (SELECT compressed FROM jobs WHERE id = 'small') THEN "
      "RAISE EXCEPTION 'bodies are not stored as expected'; END IF; END $$",
      backend_.database());
}

}  // namespace
}  // namespace quell::testing
