// What controllers hear when `quell serve` stops (SIGTERM, SIGINT): open streams are closed
// ("closed", message "shutdown") and unfinished requests answered ("interrupted") before the
// participant is deleted.
#include <gtest/gtest.h>

#include <signal.h>

#include <thread>

#include "dds_support.hpp"
#include "quell/dds/convert.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr std::int32_t kWindow = 500;  // W: small, so that a few segments release commands

// Segment `sequence` of a stream of the seed job's axes, 100 samples of a slow ramp per axis.
dds::TrajectorySegment ramp_segment(const json& job, const std::string& id,
                                    std::uint64_t sequence) {
  dds::TrajectorySegment segment;
  segment.stream_id(id);
  segment.sequence_number(sequence);
  segment.sample_time_s(1e-4);
  if (sequence == 0) {
    for (const json& axis : job["axes"]) {
      dds::StreamAxis declared;
      declared.name(axis["name"]);
      declared.plant().push_back(dds::plant_from_c1(axis["plant"], ""));
      segment.axes().push_back(declared);
    }
    segment.lookahead().degree(3);
    segment.lookahead().knot_spacing_samples(50);
    segment.lookahead().window_samples(kWindow);
    segment.lookahead().commit_samples(250);
  }
  for (std::size_t a = 0; a < job["axes"].size(); ++a) {
    std::vector<double> samples(100);
    for (std::size_t k = 0; k < samples.size(); ++k)
      samples[k] = 1e-6 * static_cast<double>(sequence * 100 + k);
    segment.samples().push_back(std::move(samples));
  }
  return segment;
}

// Sends `count` segments of stream `id` and returns the command samples the answers held.
std::uint64_t stream_some(dds::Controller& controller, const json& job, const std::string& id,
                          std::uint64_t count) {
  std::uint64_t received = 0;
  for (std::uint64_t s = 0; s < count; ++s) {
    EXPECT_TRUE(controller.send_segment(ramp_segment(job, id, s)));
    const auto reply = controller.next_command(id, 20s);
    if (!reply) {
      ADD_FAILURE() << id << ": no answer to segment " << s;
      return received;
    }
    EXPECT_EQ(reply->status(), "ok") << reply->message();
    if (!reply->commands().empty()) received += reply->commands().front().size();
  }
  return received;
}

TEST(DdsShutdown, OpenStreamsAreClosedBeforeTheParticipantIsDeleted) {
  const json job = load_job("seed_butterfly_job.json");
  for (const auto& [domain, signal] : {std::pair{70, SIGTERM}, std::pair{71, SIGINT}}) {
    TempDir dir;
    ServerProcess server(dir.path() / "data", dds_serve_args(domain));
    ASSERT_TRUE(server.started()) << server.banner();
    dds::Controller controller(controller_config(domain));
    ASSERT_TRUE(controller.wait_for_service(20s));

    // "long" has released commands (10 x 100 samples, W 500), "short" none yet.
    const std::uint64_t sent_long = stream_some(controller, job, "long", 10);
    EXPECT_EQ(sent_long, 10u * 100u - kWindow);
    EXPECT_EQ(stream_some(controller, job, "short", 1), 0u);

    EXPECT_EQ(server.stop(signal), 0) << server.log();
    for (const auto& [id, next, first] :
         {std::tuple{"long", 10u, sent_long}, std::tuple{"short", 1u, std::uint64_t{0}}}) {
      const auto closed = controller.next_command(id, 5s);
      ASSERT_TRUE(closed.has_value()) << id << ": no notice before the service left";
      EXPECT_EQ(closed->status(), "closed") << id;
      EXPECT_EQ(closed->message(), "shutdown") << id;
      EXPECT_EQ(closed->sequence_number(), next) << id << ": the segment it expected next";
      EXPECT_EQ(closed->first_sample(), first) << id << ": the samples sent before";
      EXPECT_EQ(closed->delay_samples(), kWindow) << id;
      EXPECT_TRUE(closed->commands().empty()) << id;
    }
    EXPECT_NE(server.log().find("\"reason\":\"shutdown\""), std::string::npos) << server.log();
    EXPECT_NE(server.log().find("\"acknowledged\":true,\"event\":\"dds_stopping\""),
              std::string::npos)
        << server.log();
  }
}

TEST(DdsShutdown, AQueuedRequestIsAnsweredInterruptedAndRunsAfterARestart) {
  const int domain = 72;
  TempDir dir;
  const json job = load_job("seed_butterfly_job_small.json");
  dds::Controller controller(controller_config(domain));
  std::string job_id;
  {
    // No workers: the job stays queued until the service stops.
    ServerProcess server(dir.path() / "data", dds_serve_args(domain, {"--workers", "0"}));
    ASSERT_TRUE(server.started()) << server.banner();
    ASSERT_TRUE(controller.wait_for_service(20s));
    ASSERT_TRUE(controller.send_request(dds::request_from_c2(job, "waiting")));
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (server.log().find("\"event\":\"dds_request\"") == std::string::npos &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(20ms);
    }
    ASSERT_NE(server.log().find("\"event\":\"dds_request\""), std::string::npos) << server.log();
    EXPECT_EQ(server.stop(SIGTERM), 0) << server.log();

    const auto reply = controller.wait_for_result("waiting", 5s);
    ASSERT_TRUE(reply.has_value()) << "no answer before the service left";
    EXPECT_EQ(reply->status(), "interrupted");
    EXPECT_EQ(reply->error_code(), "shutdown");
    EXPECT_FALSE(reply->job_id().empty());
    EXPECT_NE(reply->error_message().find(reply->job_id()), std::string::npos);
    job_id = reply->job_id();
  }
  // The job was kept: the next start runs it, and REST serves its result. DDS does not
  // publish it (which request it answers is not stored): the controller hears nothing more.
  ServerProcess restarted(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(restarted.started()) << restarted.banner();
  EXPECT_EQ(restarted.wait_for_job(job_id).value("status", ""), "succeeded");
  EXPECT_EQ(restarted.get("/api/v1/jobs/" + job_id + "/result").status, 200);
  EXPECT_FALSE(controller.wait_for_result("waiting", 1s).has_value());
}

}  // namespace
}  // namespace quell::testing
