// Issue 18, access: a tokens file with tenants and scopes, refusal on the headers (before a
// body is read or asked for), tenants seeing only their own jobs, and the connection cap.
// Each test reproduces a probe finding on the build before it (see the comments).
#include <fstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

const client::Headers kCam{{"Authorization", "Bearer cam-token-0123456789"}};
const client::Headers kMill{{"Authorization", "Bearer mill-token-0123456789"}};
const client::Headers kOps{{"Authorization", "Bearer ops-token-0123456789"}};

// cam and mill submit; ops is admin, given by its hash (printf %s ops-token-0123456789 |
// sha256sum).
fs::path write_tokens(const fs::path& dir) {
  const fs::path path = dir / "tokens.json";
  std::ofstream(path) << R"({"tenants": [
    {"name": "cam", "token": "cam-token-0123456789", "scopes": ["read", "submit"]},
    {"name": "mill", "token": "mill-token-0123456789", "scopes": ["read", "submit"]},
    {"name": "ops", "token_sha256":
       "d51a4891ede9d7c8a89088e5f255d5852a7154ab4b92ad562614e8d0824bfc2b", "scopes": ["admin"]}]})";
  return path;
}

// --token-file: the one token of older setups (tenant "admin"), so that these tests also run
// against a build before tenants (QUELL_TEST_SERVER) and show what it did.
std::vector<std::string> admin_token_args(const fs::path& dir) {
  std::ofstream(dir / "token") << "ops-token-0123456789\n";
  return {"--token-file", (dir / "token").string()};
}

std::vector<std::string> job_ids(const client::Response& list) {
  std::vector<std::string> ids;
  const json parsed = json::parse(list.body);
  for (const json& job : parsed["jobs"]) ids.push_back(job["id"]);
  return ids;
}

TEST(AccessTest, RefusedOnTheHeadersBeforeTheBody) {
  // Before: the 401 came only after the whole body (up to 64 MB) was read, so this request,
  // whose body never comes, waited for the 30 s read timeout.
  TempDir dir;
  ServerProcess server(dir.path() / "data", admin_token_args(dir.path()));
  ASSERT_TRUE(server.started());
  for (const std::string& authorization :
       {std::string(), std::string("Authorization: Bearer wrong-token-0123456789\r\n")}) {
    client::Connection connection("127.0.0.1", server.port(), 5s);
    connection.send_raw(
        "POST /api/v1/jobs HTTP/1.1\r\nHost: q\r\nContent-Type: application/json\r\n" +
        authorization + "Content-Length: 60000000\r\n\r\n");
    const client::Response refused = connection.read_response();
    EXPECT_EQ(refused.status, 401) << authorization;
    EXPECT_EQ(refused.header("connection").value_or(""), "close");
    EXPECT_TRUE(connection.peer_closed());
  }
}

TEST(AccessTest, NoContinueForAnUnauthorizedBody) {
  // Before: "Expect: 100-continue" was answered "100 Continue" whatever the token, inviting
  // the body (8 such uploads took the server from 16 to 485 MB); this client skips a 100 and
  // then waited for a final answer that never came.
  TempDir dir;
  ServerProcess server(dir.path() / "data", admin_token_args(dir.path()));
  ASSERT_TRUE(server.started());
  const std::string head =
      "POST /api/v1/jobs HTTP/1.1\r\nHost: q\r\nContent-Type: application/json\r\n"
      "Expect: 100-continue\r\nContent-Length: 50000000\r\n";
  {
    client::Connection connection("127.0.0.1", server.port(), 5s);
    connection.send_raw(head + "\r\n");
    EXPECT_EQ(connection.read_response().status, 401);
  }
  {
    // A read-only tenant may not submit: 403, still before the body.
    const fs::path tokens = dir.path() / "viewer.json";
    std::ofstream(tokens) << R"({"tenants": [{"name": "viewer", "token":
        "viewer-token-0123456789", "scopes": ["read"]}]})";
    ServerProcess viewer_only(dir.path() / "data2", {"--tokens", tokens.string()});
    ASSERT_TRUE(viewer_only.started());
    client::Connection connection("127.0.0.1", viewer_only.port(), 5s);
    connection.send_raw(head + "Authorization: Bearer viewer-token-0123456789\r\n\r\n");
    const client::Response forbidden = connection.read_response();
    EXPECT_EQ(forbidden.status, 403);
    EXPECT_THAT(forbidden.body, HasSubstr("lacks the submit scope"));
  }
  // Authorized: the body is read (the client skips the interim 100) and the job queued.
  const std::string body = tiny_job().dump();
  client::Connection connection("127.0.0.1", server.port(), 5s);
  connection.send_raw(
      "POST /api/v1/jobs HTTP/1.1\r\nHost: q\r\nContent-Type: application/json\r\n"
      "Expect: 100-continue\r\nAuthorization: Bearer ops-token-0123456789\r\nContent-Length: " +
      std::to_string(body.size()) + "\r\n\r\n");
  connection.send_raw(body);
  EXPECT_EQ(connection.read_response().status, 202);
}

TEST(AccessTest, EveryRouteButHealthAndTheDashboardNeedsAToken) {
  // Before: every GET was open to anyone who reached the port.
  TempDir dir;
  const fs::path web = dir.path() / "web";
  fs::create_directories(web);
  std::ofstream(web / "index.html") << "dashboard";
  ServerProcess server(dir.path() / "data",
                       {"--tokens", write_tokens(dir.path()).string(), "--web-root", web.string()});
  ASSERT_TRUE(server.started());
  EXPECT_EQ(server.get("/api/v1/health").status, 200);
  EXPECT_EQ(server.get("/health").status, 200);
  EXPECT_EQ(server.get("/").body, "dashboard");
  for (const char* target : {"/api/v1/jobs", "/api/v1/plants", "/api/v1/series", "/metrics",
                             "/api/v1/metrics", "/api/v1/jobs/x/result"}) {
    const client::Response refused = server.get(target);
    EXPECT_EQ(refused.status, 401) << target;
    EXPECT_EQ(refused.header("www-authenticate").value_or(""), "Bearer") << target;
    EXPECT_EQ(server.get(target, {{"Authorization", "Bearer not-a-token-0123"}}).status, 401);
  }
  EXPECT_EQ(server.get("/api/v1/jobs", kCam).status, 200);
  EXPECT_EQ(server.get("/metrics", kOps).status, 200);
}

TEST(AccessTest, TenantsSeeAndCancelOnlyTheirOwnJobs) {
  // Before: the one token could cancel anyone's jobs.
  TempDir dir;
  const std::vector<std::string> args = {"--tokens", write_tokens(dir.path()).string(), "--workers",
                                         "0"};
  std::string cam_job;
  {
    ServerProcess server(dir.path() / "data", args);
    ASSERT_TRUE(server.started());
    const client::Response posted = server.post("/api/v1/jobs", tiny_job().dump(), kCam);
    ASSERT_EQ(posted.status, 202) << posted.body;
    cam_job = json::parse(posted.body)["id"];
    EXPECT_EQ(server.del("/api/v1/jobs/" + cam_job, kMill).status, 404);
    EXPECT_EQ(server.get("/api/v1/jobs/" + cam_job, kMill).status, 404);
    EXPECT_THAT(job_ids(server.get("/api/v1/jobs", kMill)), ::testing::IsEmpty());
    EXPECT_EQ(server.stop(SIGTERM), 0);
  }
  // The owner is stored with the job: it holds after a restart.
  ServerProcess server(dir.path() / "data", args);
  ASSERT_TRUE(server.started());
  EXPECT_THAT(job_ids(server.get("/api/v1/jobs", kCam)), ::testing::ElementsAre(cam_job));
  EXPECT_THAT(job_ids(server.get("/api/v1/jobs", kOps)), ::testing::ElementsAre(cam_job));
  EXPECT_EQ(json::parse(server.get("/api/v1/jobs/" + cam_job, kOps).body)["owner"], "cam");
  EXPECT_EQ(server.del("/api/v1/jobs/" + cam_job, kMill).status, 404);
  EXPECT_EQ(server.del("/api/v1/jobs/" + cam_job, kCam).status, 200);
}

TEST(AccessTest, AMalformedTokensFileIsRefusedAtStartUp) {
  TempDir dir;
  const fs::path tokens = dir.path() / "tokens.json";
  std::ofstream(tokens) << R"({"tenants": [
    {"name": "cam", "token": "cam-token-0123456789", "scopes": ["read"]},
    {"name": "mill", "token": "mill-token-0123456789", "scopes": ["write"]}]})";
  ServerProcess refused(dir.path() / "data", {"--tokens", tokens.string()});
  EXPECT_FALSE(refused.started());
  EXPECT_EQ(refused.stop(SIGTERM), 2);
  EXPECT_THAT(refused.log(), HasSubstr("tenants[1].scopes[0]: unknown scope \"write\""));
}

TEST(AccessTest, ConnectionsBeyondTheCapGet503) {
  // Before: no cap (3000 idle connections were held open).
  TempDir dir;
  ServerProcess server(dir.path() / "data", {"--max-connections", "4"});
  ASSERT_TRUE(server.started());
  std::vector<client::Connection> held;
  for (int i = 0; i < 4; ++i) {
    held.emplace_back("127.0.0.1", server.port(), 5s);
    // Answered, so the server holds the connection as a session.
    EXPECT_EQ(held.back().request("GET", "/api/v1/health").status, 200);
  }
  client::Connection extra("127.0.0.1", server.port(), 5s);
  const client::Response refused = extra.read_response();
  EXPECT_EQ(refused.status, 503);
  EXPECT_EQ(json::parse(refused.body)["error"]["code"], "too_many_connections");
  EXPECT_TRUE(extra.peer_closed());
  held.pop_back();  // one closes: a new connection is served again (once the server saw it)
  client::Response metrics;
  for (int attempt = 0; attempt < 50 && metrics.status != 200; ++attempt) {
    std::this_thread::sleep_for(20ms);
    try {
      metrics = client::Connection("127.0.0.1", server.port(), 5s).request("GET", "/metrics");
    } catch (const client::HttpError&) {
      metrics = {};
    }
  }
  ASSERT_EQ(metrics.status, 200);
  EXPECT_THAT(metrics.body, HasSubstr("quell_http_connections_max 4\n"));
  EXPECT_THAT(metrics.body, ::testing::ContainsRegex("quell_http_connections_refused_total [1-9]"));
}

TEST(AccessTest, OffLoopbackWithoutATokenWarns) {
  TempDir dir;
  ServerProcess server(dir.path() / "data",
                       {"--listen", "0.0.0.0:0", "--allow-remote-without-token"});
  EXPECT_THAT(server.banner(), HasSubstr("listening on http://0.0.0.0:"));
  EXPECT_THAT(server.log(), HasSubstr("\"event\":\"open_to_network\""));
}

}  // namespace
}  // namespace quell::testing
