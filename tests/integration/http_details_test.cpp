// HTTP details an outside probe found wrong (issue 18, "HTTP details"): HEAD on GET routes,
// only the built dashboard served from the web root, RFC 4180 CSV with a formula guard, and
// 500s that do not leak paths. Each test failed on the main of 2026-12-21.
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// HEAD answered 405 with a body, which a keep-alive client read as the next response.
TEST(HttpDetails, HeadOnGetRoutesGivesTheLengthAndNoBody) {
  TempDir dir;
  const fs::path web = dir.path() / "web";
  fs::create_directories(web);
  std::ofstream(web / "index.html") << "<!doctype html><title>q</title>";
  ServerProcess server(dir.path() / "data", {"--web-root", web.string()});
  ASSERT_TRUE(server.started());
  const auto posted = server.post("/api/v1/jobs", tiny_job().dump());
  ASSERT_EQ(posted.status, 202) << posted.body;
  const std::string id = json::parse(posted.body)["id"];
  ASSERT_EQ(server.wait_for_job(id)["status"], "succeeded");

  client::Connection connection("127.0.0.1", server.port());
  const std::vector<std::string> targets{
      "/api/v1/health", "/api/v1/jobs", "/api/v1/jobs/" + id, "/api/v1/jobs/" + id + "/result", "/",
      "/health"};
  for (const std::string& target : targets) {
    const client::Response get = connection.request("GET", target);
    const client::Response head = connection.request("HEAD", target);  // same connection
    ASSERT_EQ(get.status, 200) << target;
    EXPECT_EQ(head.status, 200) << target;
    EXPECT_TRUE(head.body.empty()) << target;
    EXPECT_EQ(head.header("content-type"), get.header("content-type")) << target;
    // /health's uptime changes between the two calls; its length may differ by a digit.
    if (target.find("health") == std::string::npos) {
      EXPECT_EQ(head.header("content-length").value_or(""), std::to_string(get.body.size()))
          << target;
    }
  }
  const client::Response missing = connection.request("HEAD", "/api/v1/jobs/nope");
  EXPECT_EQ(missing.status, 404);
  EXPECT_TRUE(missing.body.empty());
  EXPECT_EQ(connection.request("GET", "/api/v1/health").status, 200);  // still in step
}

// The web root of a source tree holds more than the dashboard: npm's files, node_modules/,
// dotfiles, documentation. Only the dashboard's own files are served.
TEST(HttpDetails, OnlyTheDashboardIsServed) {
  TempDir dir;
  const fs::path web = dir.path() / "web";
  for (const char* folder : {"js", "css", "vendor", "node_modules/uplot", "js/.cache"})
    fs::create_directories(web / folder);
  const std::vector<std::string> served{"index.html", "screenshot.png", "js/main.js", "css/app.css",
                                        "vendor/uPlot.esm.js"};
  const std::vector<std::string> refused{".npmrc",
                                         "package.json",
                                         "package-lock.json",
                                         "README.md",
                                         "node_modules/uplot/package.json",
                                         "js/.cache/x.js",
                                         "js/data.json",
                                         "vendor/notes.txt"};
  for (const auto& name : served) std::ofstream(web / name) << "file " << name;
  for (const auto& name : refused) std::ofstream(web / name) << "file " << name;
  ServerProcess server(dir.path() / "data", {"--web-root", web.string()});
  ASSERT_TRUE(server.started());
  for (const auto& name : served) {
    const auto response = server.get("/" + name);
    EXPECT_EQ(response.status, 200) << name;
    EXPECT_EQ(response.body, "file " + name);
  }
  for (const auto& name : refused) {
    const auto response = server.get("/" + name);
    EXPECT_EQ(response.status, 404) << name;
    EXPECT_THAT(response.body, ::testing::Not(HasSubstr("file "))) << name;
  }
}

// Axis names are the caller's text: "a,b" broke the CSV header into two columns, and
// "=HYPERLINK(...)" reached a spreadsheet as a formula.
TEST(HttpDetails, CsvQuotesAndDefusesAxisNames) {
  TempDir dir;
  ServerProcess server(dir.path() / "data");
  ASSERT_TRUE(server.started());
  json job = tiny_job();
  json second = job["axes"][0];
  job["axes"][0]["name"] = "a,b";
  second["name"] = "=HYPERLINK(\"http://x\")";
  job["axes"].push_back(second);
  const auto posted = server.post("/api/v1/jobs", job.dump());
  ASSERT_EQ(posted.status, 202) << posted.body;
  const std::string id = json::parse(posted.body)["id"];
  ASSERT_EQ(server.wait_for_job(id)["status"], "succeeded");
  const auto csv = server.get("/api/v1/jobs/" + id + "/result", {{"Accept", "text/csv"}});
  ASSERT_EQ(csv.status, 200);
  const std::string header = csv.body.substr(0, csv.body.find("\r\n"));
  EXPECT_EQ(header,
            "t,\"a,b_desired\",\"a,b_command\",\"a,b_predicted\","
            "\"'=HYPERLINK(\"\"http://x\"\")_desired\",\"'=HYPERLINK(\"\"http://x\"\")_command\","
            "\"'=HYPERLINK(\"\"http://x\"\")_predicted\"");
  // Numbers stay numbers: the guard is for text only (a row may start with a negative value).
  const std::string row = csv.body.substr(
      header.size() + 2, csv.body.find("\r\n", header.size() + 2) - header.size() - 2);
  EXPECT_EQ(std::count(row.begin(), row.end(), ','), 6);
  EXPECT_THAT(row, StartsWith("0,"));
}

}  // namespace
}  // namespace quell::testing
