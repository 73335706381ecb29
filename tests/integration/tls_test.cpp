// Issue 18: HTTPS with --tls-cert and --tls-key (Beast over OpenSSL), tried with a throwaway
// self-signed certificate made by the openssl program and curl as the client.
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "run_program.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using ::testing::HasSubstr;

TEST(TlsTest, ServesHttpsWithAThrowawayCertificate) {
  TempDir dir;
  const std::string cert = (dir.path() / "cert.pem").string();
  const std::string key = (dir.path() / "key.pem").string();
  const ProgramRun made = run_program(
      "/usr/bin/openssl",
      {"req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1", "-subj", "/CN=localhost",
       "-addext", "subjectAltName=IP:127.0.0.1", "-keyout", key, "-out", cert});
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const fs::path tokens = dir.path() / "tokens.json";
  std::ofstream(tokens) << R"({"tenants": [{"name": "cam", "token": "cam-token-0123456789",
                                            "scopes": ["read", "submit"]}]})";
  ServerProcess server(dir.path() / "data",
                       {"--tls-cert", cert, "--tls-key", key, "--tokens", tokens.string()});
  ASSERT_TRUE(server.started()) << server.banner();
  EXPECT_THAT(server.banner(), HasSubstr("listening on https://127.0.0.1:"));
  const std::string base = "https://127.0.0.1:" + std::to_string(server.port());

  const ProgramRun health =
      run_program("/usr/bin/curl", {"-sS", "--cacert", cert, base + "/api/v1/health"});
  EXPECT_EQ(health.exit_code, 0) << health.err;
  EXPECT_THAT(health.out, HasSubstr("\"status\":\"ok\""));
  const ProgramRun jobs = run_program(
      "/usr/bin/curl", {"-sS", "--cacert", cert, "-H", "Authorization: Bearer cam-token-0123456789",
                        "-w", "%{http_code}", base + "/api/v1/jobs"});
  EXPECT_EQ(jobs.exit_code, 0) << jobs.err;
  EXPECT_THAT(jobs.out, HasSubstr("{\"jobs\":[]}200"));
  // The certificate is checked: without the CA curl refuses, and plain HTTP gets no answer.
  EXPECT_NE(run_program("/usr/bin/curl", {"-sS", base + "/api/v1/health"}).exit_code, 0);
  const ProgramRun plain = run_program(
      "/usr/bin/curl", {"-sS", "--max-time", "5",
                        "http://127.0.0.1:" + std::to_string(server.port()) + "/api/v1/health"});
  EXPECT_NE(plain.exit_code, 0);
  EXPECT_THAT(plain.out, ::testing::Not(HasSubstr("\"status\":\"ok\"")));
  // A certificate that is not one is refused at start-up, naming the option.
  ServerProcess refused(dir.path() / "data2", {"--tls-cert", tokens.string(), "--tls-key", key});
  EXPECT_FALSE(refused.started());
  refused.stop(SIGTERM);
  EXPECT_THAT(refused.log(), HasSubstr("--tls-cert " + tokens.string()));
}

}  // namespace
}  // namespace quell::testing
