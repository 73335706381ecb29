// `quell serve --store postgresql://...` end to end: a real server on 127.0.0.1 and a real
// PostgreSQL cluster. What a restart must keep (jobs, plants, results bit for bit), queued jobs
// run after a restart, and a database that is down is 503 with Retry-After, nothing lost.
#include <csignal>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "run_program.hpp"
#include "server_process.hpp"
#include "store_backends.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

class PostgresServeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const std::string why = backend_.why_unavailable(); !why.empty()) GTEST_SKIP() << why;
  }
  std::vector<std::string> args(std::vector<std::string> more = {}) const {
    more.insert(more.begin(), {"--store", backend_.uri()});
    return more;
  }
  PostgresBackend backend_;
  TempDir dir_;
};

TEST_F(PostgresServeTest, SeedJobResultAndPlantSurviveARestartBitForBit) {
  const fs::path data = dir_.path() / "data";
  const std::string seed = read_text(kSharedTestData / "seed_butterfly_job.json");
  const json plant = {{"name", "p"}, {"model", tiny_job()["axes"][0]["plant"]["model"]}};
  std::string id;
  std::string plant_id;
  std::string result;
  {
    ServerProcess server(data, args());
    ASSERT_TRUE(server.started());
    const auto created = server.post("/api/v1/plants", plant.dump());
    ASSERT_EQ(created.status, 201) << created.body;
    plant_id = json::parse(created.body)["id"];
    const auto posted = server.post("/api/v1/jobs", seed);
    ASSERT_EQ(posted.status, 202) << posted.body;
    id = json::parse(posted.body)["id"];
    ASSERT_EQ(server.wait_for_job(id)["status"], "succeeded");
    const auto got = server.get("/api/v1/jobs/" + id + "/result");
    ASSERT_EQ(got.status, 200);
    result = got.body;
    EXPECT_EQ(server.stop(SIGTERM), 0);
  }
  // Nothing of the store is in --data: only the cache of results to stream.
  EXPECT_FALSE(fs::exists(data / "jobs"));
  EXPECT_TRUE(fs::exists(data / "result_cache"));
  ServerProcess again(data, args());
  ASSERT_TRUE(again.started());
  const json view = json::parse(again.get("/api/v1/jobs/" + id).body);
  EXPECT_EQ(view["status"], "succeeded");
  const auto served = again.get("/api/v1/jobs/" + id + "/result");
  ASSERT_EQ(served.status, 200);
  EXPECT_EQ(served.body, result);  // byte for byte
  const auto all = again.get("/api/v1/jobs/" + id + "/result?series=all");
  ASSERT_EQ(all.status, 200);
  EXPECT_THAT(all.body, HasSubstr("\"command\""));
  EXPECT_EQ(again.get("/api/v1/plants/" + plant_id).status, 200);
  EXPECT_THAT(again.log(), Not(HasSubstr("re-queued")));
}

TEST_F(PostgresServeTest, QueuedJobsRunAfterARestart) {
  const fs::path data = dir_.path() / "data";
  std::string id;
  {
    ServerProcess server(data, args({"--workers", "0"}));  // accepts, runs nothing
    ASSERT_TRUE(server.started());
    const auto posted = server.post("/api/v1/jobs", tiny_job().dump());
    ASSERT_EQ(posted.status, 202) << posted.body;
    id = json::parse(posted.body)["id"];
    EXPECT_EQ(server.stop(SIGKILL), 128 + SIGKILL);
  }
  ServerProcess again(data, args({"--workers", "1"}));
  ASSERT_TRUE(again.started());
  EXPECT_EQ(again.wait_for_job(id)["status"], "succeeded");
  EXPECT_EQ(again.get("/api/v1/jobs/" + id + "/result").status, 200);
  EXPECT_THAT(again.log(), HasSubstr("re-queued job " + id));
}

TEST_F(PostgresServeTest, DatabaseDownIs503WithRetryAfterAndNothingIsLost) {
  const fs::path data = dir_.path() / "data";
  ServerProcess server(data, args());
  ASSERT_TRUE(server.started());
  shared_cluster().stop();
  const auto refused = server.post("/api/v1/jobs", tiny_job().dump());
  EXPECT_EQ(refused.status, 503) << refused.body;
  EXPECT_TRUE(refused.header("retry-after").has_value());
  EXPECT_EQ(json::parse(refused.body)["error"]["code"], "store_unavailable");
  EXPECT_THAT(refused.body, Not(HasSubstr(backend_.uri())));
  EXPECT_EQ(json::parse(server.get("/api/v1/jobs").body)["jobs"].size(), 0u);
  shared_cluster().start();
  const auto accepted = server.post("/api/v1/jobs", tiny_job().dump());
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = json::parse(accepted.body)["id"];
  EXPECT_EQ(server.wait_for_job(id)["status"], "succeeded");
}

// As tests/integration/storage_test.cpp's ResultFailingItsChecksumIsNotServed and
// DamagedStreamedResultIsNotServed, with the byte flipped in the database.
TEST_F(PostgresServeTest, ResultFailingItsChecksumIsNotServedAndRunsAgain) {
  const fs::path data = dir_.path() / "data";
  for (const char* kind : {"full", "served"}) {
    std::string id;
    {
      ServerProcess server(data, args());
      ASSERT_TRUE(server.started());
      const auto posted = server.post("/api/v1/jobs", tiny_job().dump());
      ASSERT_EQ(posted.status, 202) << posted.body;
      id = json::parse(posted.body)["id"];
      ASSERT_EQ(server.wait_for_job(id)["status"], "succeeded");
      EXPECT_EQ(server.stop(SIGTERM), 0);
    }
    shared_cluster().exec(
        "UPDATE results SET body = set_byte(body, length(body) / 2, "
        "get_byte(body, length(body) / 2) # 1) WHERE job_id = '" +
            id + "' AND kind = '" + kind + "'",
        backend_.database());
    {
      ServerProcess server(data, args());
      ASSERT_TRUE(server.started());
      const auto refused = server.get("/api/v1/jobs/" + id + "/result");
      EXPECT_EQ(refused.status, 500) << kind;
      EXPECT_EQ(json::parse(refused.body)["error"]["code"], "result_damaged") << kind;
      const json view = json::parse(server.get("/api/v1/jobs/" + id).body);
      EXPECT_EQ(view["result_available"], false) << kind;
      EXPECT_EQ(view["error"]["code"], "storage_error") << kind;
    }
    ServerProcess again(data, args());
    ASSERT_TRUE(again.started());
    EXPECT_EQ(again.wait_for_job(id)["status"], "succeeded") << kind;
    EXPECT_EQ(again.get("/api/v1/jobs/" + id + "/result").status, 200) << kind;
    EXPECT_THAT(again.log(), HasSubstr("re-queued job " + id)) << kind;
  }
}

TEST_F(PostgresServeTest, UnreachableDatabaseAtStartIsAClearError) {
  const ProgramRun run =
      run_program(QUELL_CLI_PATH,
                  {"serve", "--listen", "127.0.0.1:0", "--data", (dir_.path() / "d").string(),
                   "--store", "postgresql://postgres@127.0.0.1:1/none"},
                  "/dev/null", std::chrono::seconds(30));
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_THAT(run.err, HasSubstr("cannot reach PostgreSQL"));
}

}  // namespace
}  // namespace quell::testing
