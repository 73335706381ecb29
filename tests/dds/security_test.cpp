// DDS Security on loopback: with `quell serve --dds-security DIR`, a controller with an
// identity of the domain's CA and signed permissions is served; one without credentials, or
// with a certificate of another CA, matches nothing, gets nothing and leaves no trace in the
// service's log.
#include <gtest/gtest.h>

#include "dds_support.hpp"
#include "quell/dds/convert.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// proto/security/make_identities.sh OUT: a fresh CA with identities "service", "controller".
fs::path make_identities(const fs::path& out) {
  const fs::path script =
      fs::path(QUELL_QOS_FILE).parent_path() / "security" / "make_identities.sh";
  const ProgramRun run = run_program("/bin/sh", {script.string(), out.string()});
  EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
  return out;
}

dds::DdsConfig secured(int domain, const fs::path& identity) {
  dds::DdsConfig config = controller_config(domain);
  config.security_dir = identity;
  return config;
}

TEST(DdsSecurity, OnlyAControllerWithTheDomainsCredentialsIsServed) {
  const int domain = 75;
  TempDir dir;
  const fs::path ours = make_identities(dir.path() / "ours");
  const fs::path theirs = make_identities(dir.path() / "theirs");  // another CA
  ServerProcess server(dir.path() / "data",
                       dds_serve_args(domain, {"--dds-security", (ours / "service").string()}));
  ASSERT_TRUE(server.started()) << server.banner();
  const json job = load_job("seed_butterfly_job_small.json");

  dds::Controller trusted(secured(domain, ours / "controller"));
  ASSERT_TRUE(trusted.wait_for_service(20s)) << server.log();
  ASSERT_TRUE(trusted.send_request(dds::request_from_c2(job, "trusted")));
  const auto answer = trusted.wait_for_result("trusted", 60s);
  ASSERT_TRUE(answer.has_value());
  EXPECT_EQ(answer->status(), "succeeded") << answer->error_message();

  dds::Controller anonymous(controller_config(domain));
  dds::Controller foreign(secured(domain, theirs / "controller"));
  for (auto& [name, controller] :
       {std::pair{"anonymous", &anonymous}, std::pair{"foreign", &foreign}}) {
    EXPECT_FALSE(controller->wait_for_service(3s)) << name << " matched the secured service";
    // Written anyway: nobody reads it, nothing answers.
    EXPECT_TRUE(controller->send_request(dds::request_from_c2(job, name)));
    dds::TrajectorySegment segment;
    segment.stream_id(name);
    EXPECT_TRUE(controller->send_segment(segment));
  }
  for (auto& [name, controller] :
       {std::pair{"anonymous", &anonymous}, std::pair{"foreign", &foreign}}) {
    EXPECT_FALSE(controller->wait_for_result(name, 2s).has_value()) << name;
    EXPECT_FALSE(controller->next_command(name, 100ms).has_value()) << name;
    EXPECT_EQ(controller->deliveries().results, 0u) << name;
    EXPECT_EQ(server.log().find(std::string("\"") + name + "\""), std::string::npos)
        << name << " reached the service:\n"
        << server.log();
  }
  // The trusted controller is still served.
  ASSERT_TRUE(trusted.send_request(dds::request_from_c2(job, "trusted-again")));
  const auto again = trusted.wait_for_result("trusted-again", 60s);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->status(), "succeeded");
}

}  // namespace
}  // namespace quell::testing
