// Request/reply over DDS: the same job queue and results as REST and the CLI.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "dds_support.hpp"
#include "quell/dds/convert.hpp"
#include "quell/dds/match_tracker.hpp"
#include "quell/dds/participant.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

void expect_same_series(const json& a, const json& b) {
  ASSERT_EQ(a.at("axes").size(), b.at("axes").size());
  for (std::size_t i = 0; i < a["axes"].size(); ++i) {
    for (const char* series : {"command", "predicted_output", "control_points"}) {
      // Same solver on the same job: equal to the last bit, sample for sample.
      EXPECT_EQ(doubles(a["axes"][i][series]), doubles(b["axes"][i][series]))
          << "axes[" << i << "]." << series;
    }
  }
}

TEST(DdsRequest, ReplyEqualsTheCliSampleForSample) {
  const int domain = 41;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();

  const fs::path job = kSharedTestData / "seed_butterfly_job_small.json";
  const fs::path dds_result = dir.path() / "dds.json";
  const fs::path cli_result = dir.path() / "cli.json";
  const ProgramRun controller =
      run_program(QUELL_CONTROLLER_PATH,
                  {"--dds-domain", std::to_string(domain), "--dds-qos", QUELL_QOS_FILE, "--job",
                   job.string(), "--request", dds_result.string(), "--stream-id", "seed-small"});
  ASSERT_EQ(controller.exit_code, 0) << controller.out << controller.err;
  const ProgramRun cli =
      run_program(QUELL_CLI_PATH, {"compensate", job.string(), "-o", cli_result.string()});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;

  const json from_dds = json::parse(read_text(dds_result));
  const json from_cli = json::parse(read_text(cli_result));
  EXPECT_EQ(from_dds.at("status"), "succeeded");
  expect_same_series(from_dds, from_cli);
  EXPECT_EQ(from_dds["axes"][0]["metrics"]["rms_error"],
            from_cli["axes"][0]["metrics"]["rms_error"]);

  // The DDS job went through the REST job queue: REST knows it by the job id DDS returned.
  const client::Response view =
      server.get("/api/v1/jobs/" + from_dds.at("job_id").get<std::string>());
  ASSERT_EQ(view.status, 200) << view.body;
  EXPECT_EQ(json::parse(view.body).at("status"), "succeeded");
}

TEST(DdsRequest, PlantsPublishedOverDdsAreStoredAndDdsEqualsRest) {
  const int domain = 42;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller controller(controller_config(domain));
  ASSERT_TRUE(controller.wait_for_service(20s));

  // The small seed job's inline plants, published under ids and referred to by them.
  json job = load_job("seed_butterfly_job_small.json");
  for (json& axis : job["axes"]) {
    const std::string id = "dds-" + axis.at("name").get<std::string>();
    ASSERT_TRUE(controller.publish_plant(dds::plant_from_c1(axis.at("plant"), id), 10s));
    axis.erase("plant");
    axis["plant_id"] = id;
  }
  const client::Response stored = server.get("/api/v1/plants/dds-x");
  ASSERT_EQ(stored.status, 200) << stored.body;
  EXPECT_EQ(json::parse(stored.body).at("model").at("type"), "modal");

  ASSERT_TRUE(controller.send_request(dds::request_from_c2(job, "by-id")));
  const auto reply = controller.wait_for_result("by-id", 60s);
  ASSERT_TRUE(reply.has_value());
  ASSERT_EQ(reply->status(), "succeeded") << reply->error_field() << ": " << reply->error_message();

  const client::Response posted = server.post("/api/v1/jobs", job.dump());
  ASSERT_EQ(posted.status, 202) << posted.body;
  const std::string rest_id = json::parse(posted.body).at("id");
  ASSERT_EQ(server.wait_for_job(rest_id).at("status"), "succeeded");
  const client::Response rest = server.get("/api/v1/jobs/" + rest_id + "/result");
  ASSERT_EQ(rest.status, 200);
  expect_same_series(dds::result_to_c3(*reply), json::parse(rest.body));
}

TEST(DdsRequest, BadRequestsAreRejectedByFieldAndTheServiceGoesOn) {
  const int domain = 43;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller controller(controller_config(domain));
  ASSERT_TRUE(controller.wait_for_service(20s));
  const json job = load_job("seed_butterfly_job_small.json");

  struct Case {
    std::string id;
    std::function<void(json&)> spoil;
    std::string code;
    std::string field;
  };
  const std::vector<Case> cases{
      {"nan",
       [](json& j) { j["axes"][0]["desired"][5] = std::numeric_limits<double>::quiet_NaN(); },
       "invalid_field", "axes[0].desired[5]"},
      {"short", [](json& j) { j["axes"][1]["desired"].erase(3); }, "invalid_field",
       "axes[1].desired"},
      {"unknown-plant",
       [](json& j) {
         j["axes"][1].erase("plant");
         j["axes"][1]["plant_id"] = "no-such-plant";
       },
       "unknown_plant", "axes[1].plant_id"},
      {"degree",
       [](json& j) {
         j["spline"] = {{"degree", 12}};
       },
       "invalid_field", "spline.degree"},
  };
  for (const Case& c : cases) {
    json spoiled = job;
    c.spoil(spoiled);
    ASSERT_TRUE(controller.send_request(dds::request_from_c2(spoiled, c.id)));
    const auto reply = controller.wait_for_result(c.id, 30s);
    ASSERT_TRUE(reply.has_value()) << c.id;
    EXPECT_EQ(reply->status(), "rejected") << c.id;
    EXPECT_EQ(reply->error_code(), c.code) << c.id << ": " << reply->error_message();
    EXPECT_EQ(reply->error_field(), c.field) << c.id << ": " << reply->error_message();
    EXPECT_FALSE(reply->error_message().empty()) << c.id;
  }

  // options_json that is not JSON, or that repeats a typed field.
  dds::CompensationRequest broken = dds::request_from_c2(job, "broken-options");
  broken.options_json("{\"spline\": ");
  ASSERT_TRUE(controller.send_request(broken));
  auto reply = controller.wait_for_result("broken-options", 30s);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), "rejected");
  EXPECT_EQ(reply->error_field().rfind("options_json", 0), 0u) << reply->error_field();
  broken.request_id("typed-in-options");
  broken.options_json("{\"axes\": []}");
  ASSERT_TRUE(controller.send_request(broken));
  reply = controller.wait_for_result("typed-in-options", 30s);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->error_field(), "options_json.axes");

  // A plant that does not validate is not stored, and says why in the log.
  dds::PlantModel bad = dds::plant_from_c1(job["axes"][0]["plant"], "bad-plant");
  bad.modes()[0].damping_ratio(-0.1);
  ASSERT_TRUE(controller.publish_plant(bad, 10s));
  EXPECT_EQ(server.get("/api/v1/plants/bad-plant").status, 404);
  EXPECT_NE(server.log().find("\"event\":\"dds_plant_refused\""), std::string::npos);
  EXPECT_NE(server.log().find("modes[0].damping_ratio"), std::string::npos) << server.log();

  // Still serving.
  ASSERT_TRUE(controller.send_request(dds::request_from_c2(job, "good")));
  reply = controller.wait_for_result("good", 60s);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), "succeeded") << reply->error_message();
}

TEST(DdsRequest, APublisherWithoutAResultReaderDoesNotHoldUpOthers) {
  const int domain = 52;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  const json job = load_job("seed_butterfly_job_small.json");

  // A participant that only writes requests: nobody will read their results.
  dds::Participant silent(controller_config(domain));
  dds::MatchTracker silent_matches;
  eprosima::fastdds::dds::DataWriter* writer =
      silent.writer(dds::Topic::kRequests, &silent_matches);
  ASSERT_TRUE(silent_matches.wait_for_count(1, 20s));
  for (int i = 0; i < 3; ++i) {
    dds::CompensationRequest request = dds::request_from_c2(job, "unread-" + std::to_string(i));
    ASSERT_TRUE(writer->write(&request));
  }

  dds::Controller controller(controller_config(domain));
  ASSERT_TRUE(controller.wait_for_service(20s));
  ASSERT_TRUE(controller.send_request(dds::request_from_c2(job, "read")));
  const auto reply = controller.wait_for_result("read", 60s);
  ASSERT_TRUE(reply.has_value());
  EXPECT_EQ(reply->status(), "succeeded");
  // The service waited for the silent participant's reader once, not once per request.
  const std::string log = server.log();
  std::size_t waits = 0;
  for (auto at = log.find("dds_reader_missing"); at != std::string::npos;
       at = log.find("dds_reader_missing", at + 1)) {
    ++waits;
  }
  EXPECT_EQ(waits, 1u) << log;
}

}  // namespace
}  // namespace quell::testing
