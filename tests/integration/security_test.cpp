// Bearer token (--token-file), refusal to listen remotely without one, static-file traversal.
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

// --token-file: one tenant "admin" with every scope (reads need the token too since issue 18).
TEST(SecurityTest, TokenFileIsOneAdminTenant) {
  TempDir dir;
  const fs::path token_file = dir.path() / "token";
  std::ofstream(token_file) << "s3cret-token\n";
  ServerProcess server(dir.path() / "data", {"--token-file", token_file.string()});
  ASSERT_TRUE(server.started());
  const std::string plant = tiny_job()["axes"][0]["plant"].dump();

  const auto missing = server.post("/api/v1/plants", plant);
  EXPECT_EQ(missing.status, 401);
  EXPECT_EQ(missing.header("www-authenticate").value_or(""), "Bearer");
  EXPECT_EQ(json::parse(missing.body)["error"]["code"], "unauthorized");
  for (const char* wrong : {"Bearer s3cret-tokem", "Bearer s3cret-token-and-more", "Bearer ",
                            "Basic s3cret-token", "s3cret-token"}) {
    EXPECT_EQ(server.post("/api/v1/plants", plant, {{"Authorization", wrong}}).status, 401)
        << wrong;
  }
  EXPECT_EQ(server.post("/api/v1/jobs", tiny_job().dump()).status, 401);
  EXPECT_TRUE(fs::is_empty(dir.path() / "data" / "plants"));

  const client::Headers auth{{"Authorization", "Bearer s3cret-token"}};
  const auto created = server.post("/api/v1/plants", plant, auth);
  ASSERT_EQ(created.status, 201);
  const std::string id = json::parse(created.body)["id"];
  EXPECT_EQ(server.get("/api/v1/plants/" + id).status, 401);
  EXPECT_EQ(server.get("/api/v1/plants/" + id, auth).status, 200);
  EXPECT_EQ(server.del("/api/v1/plants/" + id).status, 401);
  EXPECT_EQ(server.del("/api/v1/plants/" + id, auth).status, 204);
}

TEST(SecurityTest, RemoteListenWithoutTokenIsRefused) {
  TempDir dir;
  ServerProcess refused(dir.path() / "data", {"--listen", "0.0.0.0:0"});
  EXPECT_FALSE(refused.started());
  EXPECT_EQ(refused.stop(SIGTERM), 2);
  EXPECT_THAT(refused.log(), HasSubstr("refusing to listen on non-loopback address 0.0.0.0"));

  ServerProcess allowed(dir.path() / "data",
                        {"--listen", "0.0.0.0:0", "--allow-remote-without-token"});
  EXPECT_THAT(allowed.banner(), HasSubstr("listening on http://0.0.0.0:"));
}

TEST(SecurityTest, StaticFilesCannotEscapeTheRoot) {
  TempDir dir;
  const fs::path web = dir.path() / "web";
  fs::create_directories(web / "js");
  std::ofstream(web / "index.html") << "index";
  std::ofstream(web / "js" / "app.js") << "app";
  std::ofstream(dir.path() / "secret.txt") << "TOP SECRET";
  fs::create_symlink(dir.path() / "secret.txt", web / "link.txt");
  ServerProcess server(dir.path() / "data", {"--web-root", web.string()});
  ASSERT_TRUE(server.started());
  const std::string secret_abs = (dir.path() / "secret.txt").string();
  for (const std::string& target :
       {std::string("/../secret.txt"), std::string("/js/../../secret.txt"),
        std::string("/%2e%2e/secret.txt"), std::string("/%2E%2E/secret.txt"),
        std::string("/js/%2e%2e/%2e%2e/secret.txt"), std::string("/%2e%2e%2fsecret.txt"),
        std::string("/..%5csecret.txt"), std::string("/.%2e/secret.txt"), std::string("/link.txt"),
        "/" + secret_abs, "//" + secret_abs.substr(1), std::string("/%00index.html"),
        std::string("/index.html%00.js"), std::string("/etc/passwd"),
        std::string("/%2fetc%2fpasswd")}) {
    // Sent byte for byte: the client normalizes nothing.
    client::Connection connection("127.0.0.1", server.port());
    connection.send_raw("GET " + target + " HTTP/1.1\r\nHost: q\r\n\r\n");
    const client::Response response = connection.read_response();
    EXPECT_THAT(response.status, ::testing::AnyOf(400, 404)) << target;
    EXPECT_THAT(response.body, ::testing::Not(HasSubstr("TOP SECRET"))) << target;
    EXPECT_THAT(response.body, ::testing::Not(HasSubstr("root:"))) << target;
  }
  EXPECT_EQ(server.get("/js/app.js").body, "app");
  EXPECT_EQ(server.get("/js/").status, 404);  // no index in js/, no listing either
}

}  // namespace
}  // namespace quell::testing
