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
  const json plant = {{"name", "p"}, {"model", tiny_job()["axes"][0]["plant"]["model"]}};
  for (const auto& [route, body] :
       {std::pair<std::string, std::string>{"/api/v1/jobs", tiny_job().dump()},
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

// Runs one tiny job and stops the server; returns the job's id.
std::string finished_job(const fs::path& data) {
  ServerProcess server(data);
  EXPECT_TRUE(server.started());
  const auto posted = server.post("/api/v1/jobs", tiny_job().dump());
  EXPECT_EQ(posted.status, 202) << posted.body;
  const std::string id = json::parse(posted.body).value("id", "");
  EXPECT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  return id;
}

void truncate_file(const fs::path& file) {
  fs::resize_file(file, fs::file_size(file) / 2);
}

// A truncated outcome made an intact job 404; a truncated result gave a 500 with the raw
// parser error; start-up reported neither. Now each job runs again and /health counts it.
TEST(Storage, DamagedOutcomeOrResultRunsTheJobAgainAndIsReported) {
  for (const char* damaged : {".outcome.json", ".json"}) {
    TempDir dir;
    const fs::path data = dir.path() / "data";
    const std::string id = finished_job(data);
    const auto intact = read_text(data / "results" / (id + ".json"));
    truncate_file(data / "results" / (id + damaged));
    ServerProcess server(data);
    ASSERT_TRUE(server.started());
    const json view = server.wait_for_job(id);
    EXPECT_EQ(view["status"], "succeeded") << damaged;
    const auto result = server.get("/api/v1/jobs/" + id + "/result");
    EXPECT_EQ(result.status, 200) << damaged;
    // The solve is deterministic: the same command as before (solve_ms differs, of course).
    const json again = json::parse(result.body);
    EXPECT_EQ(again["job_id"], id) << damaged;
    EXPECT_EQ(again["axes"][0]["command"], json::parse(intact)["axes"][0]["command"]) << damaged;
    const json health = json::parse(server.get("/api/v1/health").body)["store_at_start"];
    EXPECT_EQ(health[std::string(damaged) == ".json" ? "damaged_results" : "damaged_outcomes"], 1)
        << damaged;
    EXPECT_EQ(health["requeued"], 1) << damaged;
    EXPECT_THAT(server.log(), HasSubstr("is damaged")) << damaged;
    EXPECT_THAT(server.get("/metrics").body,
                HasSubstr("quell_store_at_start{kind=\"requeued\"} 1"));
  }
}

// A result of the right size with a flipped byte is caught by its checksum when it is read:
// a 500 that says so (no parser message), the job no longer claims a result, and the next
// start runs it again.
TEST(Storage, ResultFailingItsChecksumIsNotServed) {
  TempDir dir;
  const fs::path data = dir.path() / "data";
  const std::string id = finished_job(data);
  const fs::path file = data / "results" / (id + ".json");
  std::string text = read_text(file);
  const std::size_t digit = text.find_first_of("123456789", text.find("\"command\""));
  text[digit] = text[digit] == '1' ? '2' : '1';  // still valid JSON, no longer the result
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  {
    ServerProcess server(data);
    ASSERT_TRUE(server.started());
    const auto refused = server.get("/api/v1/jobs/" + id + "/result");
    EXPECT_EQ(refused.status, 500);
    EXPECT_EQ(json::parse(refused.body)["error"]["code"], "result_damaged");
    EXPECT_THAT(refused.body, HasSubstr("checksum"));
    const json view = json::parse(server.get("/api/v1/jobs/" + id).body);
    EXPECT_EQ(view["result_available"], false);
    EXPECT_EQ(view["error"]["code"], "storage_error");
  }
  ServerProcess again(data);
  ASSERT_TRUE(again.started());
  EXPECT_EQ(again.wait_for_job(id)["status"], "succeeded");
  EXPECT_EQ(again.get("/api/v1/jobs/" + id + "/result").status, 200);
}

TEST(Storage, DamagedStreamedResultIsNotServed) {
  // GET /result streams results/<id>.c3.json (issue 18): its checksum guards it as well.
  TempDir dir;
  const fs::path data = dir.path() / "data";
  const std::string id = finished_job(data);
  const fs::path file = data / "results" / (id + ".c3.json");
  std::string text = read_text(file);
  const std::size_t digit = text.find_first_of("123456789", text.find("\"command\""));
  ASSERT_NE(digit, std::string::npos);
  text[digit] = text[digit] == '1' ? '2' : '1';  // still valid JSON, no longer the result
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  ServerProcess server(data);
  ASSERT_TRUE(server.started());
  const auto refused = server.get("/api/v1/jobs/" + id + "/result");
  EXPECT_EQ(refused.status, 500);
  EXPECT_EQ(json::parse(refused.body)["error"]["code"], "result_damaged");
  EXPECT_EQ(json::parse(server.get("/api/v1/jobs/" + id).body)["result_available"], false);
}

}  // namespace
}  // namespace quell::testing
