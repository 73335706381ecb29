// Honest storage (issue 18): a status says only what is true. An outside probe found a job
// whose result could not be written (full disk, read-only directory) reported as succeeded with
// result_available, served from memory, then silently re-run after a restart; and refusals
// that leaked the data directory's path. A write is made to fail here by putting a plain file
// where the store expects a folder (ENOTDIR: this works as root, where permission bits do not).
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::Not;

void replace_folder_by_file(const fs::path& folder) {
  fs::remove_all(folder);
  std::ofstream(folder) << "not a folder";
}

void restore_folder(const fs::path& folder) {
  fs::remove(folder);
  fs::create_directories(folder);
}

TEST(Storage, ResultThatCannotBeStoredIsFailedNotSucceeded) {
  TempDir dir;
  const fs::path data = dir.path() / "data";
  std::string id;
  {
    ServerProcess server(data);
    ASSERT_TRUE(server.started());
    replace_folder_by_file(data / "results");
    const auto posted = server.post("/api/v1/jobs", tiny_job().dump());
    ASSERT_EQ(posted.status, 202) << posted.body;
    id = json::parse(posted.body)["id"];
    const json view = server.wait_for_job(id);
    EXPECT_EQ(view["status"], "failed");
    EXPECT_EQ(view["result_available"], false);
    EXPECT_EQ(view["error"]["code"], "storage_error");
    const std::string message = view["error"]["message"];
    EXPECT_THAT(message, HasSubstr("Not a directory"));
    EXPECT_THAT(message, Not(HasSubstr(data.string())));
    const auto result = server.get("/api/v1/jobs/" + id + "/result");
    EXPECT_NE(result.status, 200);  // nothing served from memory
    EXPECT_THAT(result.body, Not(HasSubstr("\"command\"")));
    EXPECT_THAT(server.log(), HasSubstr("store_failed"));
  }
  // Neither the result nor the failed outcome reached the disk: the job record is unfinished,
  // so the next start runs it again, says so, and this time it is stored.
  restore_folder(data / "results");
  ServerProcess again(data);
  ASSERT_TRUE(again.started());
  const json view = again.wait_for_job(id);
  EXPECT_EQ(view["status"], "succeeded");
  EXPECT_EQ(again.get("/api/v1/jobs/" + id + "/result").status, 200);
  EXPECT_TRUE(fs::exists(data / "results" / (id + ".json")));
  EXPECT_THAT(again.log(), HasSubstr("re-queued job " + id));
}

TEST(Storage, WritesThatCannotBeStoredAre507WithoutPaths) {
  TempDir dir;
  const fs::path data = dir.path() / "data";
  ServerProcess server(data);
  ASSERT_TRUE(server.started());
  replace_folder_by_file(data / "jobs");
  replace_folder_by_file(data / "plants");
  const json plant = {{"name", "p"},
                      {"model", tiny_job()["axes"][0]["plant"]["model"]}};
  for (const auto& [route, body] : {std::pair<std::string, std::string>{"/api/v1/jobs",
                                                                        tiny_job().dump()},
                                    {"/api/v1/plants", plant.dump()}}) {
    const auto refused = server.post(route, body);
    EXPECT_EQ(refused.status, 507) << route << ": " << refused.body;
    const json error = json::parse(refused.body)["error"];
    EXPECT_EQ(error["code"], "storage_error") << route;
    EXPECT_THAT(error["message"].get<std::string>(), Not(HasSubstr(data.string()))) << route;
  }
  // Nothing half-accepted: no job and no plant is listed.
  EXPECT_EQ(json::parse(server.get("/api/v1/jobs").body)["jobs"].size(), 0u);
  EXPECT_EQ(json::parse(server.get("/api/v1/plants").body)["plants"].size(), 0u);
}

}  // namespace
}  // namespace quell::testing
