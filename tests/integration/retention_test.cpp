// Finished jobs can be deleted and are evicted by retention (issue 18: "finished jobs can never
// be deleted and nothing is ever evicted", 1.9 MB per seed job). Disk use is in /metrics.
#include <chrono>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

std::string run(const ServerProcess& server) {
  const auto posted = server.post("/api/v1/jobs", tiny_job().dump());
  EXPECT_EQ(posted.status, 202) << posted.body;
  const std::string id = json::parse(posted.body).value("id", "");
  EXPECT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  return id;
}

double metric(const ServerProcess& server, const std::string& name) {
  const std::string text = server.get("/metrics").body;
  const auto at = text.find("\n" + name + " ");
  return at == std::string::npos ? -1 : std::stod(text.substr(at + name.size() + 2));
}

TEST(Retention, DeleteOfAFinishedJobRemovesItsFiles) {
  TempDir dir;
  const fs::path data = dir.path() / "data";
  ServerProcess server(data);
  ASSERT_TRUE(server.started());
  const std::string id = run(server);
  const auto result = json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
  const json measurement = {
      {"sample_time_s", 0.001},
      {"axes", {{{"name", "x"}, {"output", result["axes"][0]["predicted_output"]}}}}};
  ASSERT_EQ(server.post("/api/v1/jobs/" + id + "/measurements", measurement.dump()).status, 201);
  const double bytes = metric(server, "quell_store_bytes");
  EXPECT_GT(bytes, 1000);
  const auto deleted = server.del("/api/v1/jobs/" + id);
  EXPECT_EQ(deleted.status, 204) << deleted.body;
  EXPECT_EQ(server.get("/api/v1/jobs/" + id).status, 404);
  EXPECT_EQ(server.get("/api/v1/jobs/" + id + "/result").status, 404);
  EXPECT_EQ(server.get("/api/v1/jobs/" + id + "/measurements").status, 404);
  for (const fs::path& gone :
       {data / "jobs" / (id + ".json"), data / "results" / (id + ".json"),
        data / "results" / (id + ".outcome.json"), data / "measurements" / id})
    EXPECT_FALSE(fs::exists(gone)) << gone;
  EXPECT_EQ(metric(server, "quell_store_bytes"), 0);
  EXPECT_EQ(server.del("/api/v1/jobs/" + id).status, 404);
}

TEST(Retention, OldestFinishedJobsAreDeletedBeyondTheLimits) {
  TempDir dir;
  const fs::path data = dir.path() / "data";
  std::vector<std::string> ids;
  {
    ServerProcess server(data, {"--retention-max-jobs", "3"});
    ASSERT_TRUE(server.started());
    for (int i = 0; i < 5; ++i) ids.push_back(run(server));
    const json list = json::parse(server.get("/api/v1/jobs").body)["jobs"];
    ASSERT_EQ(list.size(), 3u);
    EXPECT_EQ(list[0]["id"], ids[4]);  // newest first; ids[0] and ids[1] deleted
    EXPECT_EQ(list[2]["id"], ids[2]);
    EXPECT_FALSE(fs::exists(data / "results" / (ids[0] + ".json")));
    // ids[1] is forgotten before its files go (the worker deletes them after the job that
    // pushed it out is published): wait for them, so that 3 jobs are on disk at the next start.
    for (int i = 0; i < 500 && fs::exists(data / "results" / (ids[1] + ".json")); ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    EXPECT_FALSE(fs::exists(data / "results" / (ids[1] + ".outcome.json")));
    EXPECT_THAT(server.log(), HasSubstr("\"event\":\"retention\""));
  }
  // A byte budget below one job's files keeps none; applied at start too.
  ServerProcess small(data, {"--retention-max-bytes", "1000"});
  ASSERT_TRUE(small.started());
  EXPECT_EQ(json::parse(small.get("/api/v1/jobs").body)["jobs"].size(), 0u);
  EXPECT_EQ(json::parse(small.get("/api/v1/health").body)["store_at_start"]["deleted_by_retention"],
            3);
}

}  // namespace
}  // namespace quell::testing
