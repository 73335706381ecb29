// Content-filtered replies: a controller's readers of quell/results, quell/commands and
// quell/measurement_status take only the answers to its own participant (requester), while a
// client without a filter (written from the IDL alone) still gets everything, its own too.
#include <gtest/gtest.h>

#include <thread>

#include "dds_support.hpp"
#include "quell/dds/convert.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

// Streams `count` segments of zeros (all answered "ok"; with the default W 2000 their
// commands are empty) and checks each answer names this controller as its requester.
void stream_zeros(dds::Controller& controller, const json& job, const std::string& id,
                  std::uint64_t count) {
  for (std::uint64_t s = 0; s < count; ++s) {
    dds::TrajectorySegment segment;
    segment.stream_id(id);
    segment.sequence_number(s);
    segment.sample_time_s(1e-4);
    for (const json& axis : job["axes"]) {
      if (s == 0) {
        dds::StreamAxis declared;
        declared.plant().push_back(dds::plant_from_c1(axis["plant"], ""));
        segment.axes().push_back(declared);
      }
      segment.samples().push_back(std::vector<double>(100, 0.0));
    }
    ASSERT_TRUE(controller.send_segment(segment));
    const auto reply = controller.next_command(id, 20s);
    ASSERT_TRUE(reply.has_value()) << id << ": no answer to segment " << s;
    EXPECT_EQ(reply->status(), "ok") << reply->message();
    EXPECT_EQ(reply->requester(), controller.requester_id()) << id;
  }
}

TEST(DdsContentFilter, EachControllerTakesOnlyItsOwnAnswers) {
  const int domain = 73;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller a(controller_config(domain));
  dds::Controller b(controller_config(domain));
  dds::Controller plain(controller_config(domain), {.content_filter = false});
  for (dds::Controller* c : {&a, &b, &plain}) ASSERT_TRUE(c->wait_for_service(20s));
  EXPECT_NE(a.requester_id(), b.requester_id());
  EXPECT_EQ(a.requester_id().size(), 24u);

  const json job = load_job("seed_butterfly_job.json");
  stream_zeros(a, job, "a-stream", 5);
  stream_zeros(b, job, "b-stream", 3);
  stream_zeros(plain, job, "plain-stream", 2);
  ASSERT_TRUE(
      a.send_request(dds::request_from_c2(load_job("seed_butterfly_job_small.json"), "a-request")));
  const auto result = a.wait_for_result("a-request", 60s);
  ASSERT_TRUE(result.has_value());
  EXPECT_EQ(result->status(), "succeeded") << result->error_message();
  EXPECT_EQ(result->requester(), a.requester_id());
  // A refused measurement is answered on quell/measurement_status, to b only.
  dds::MeasurementSegment measurement;
  measurement.stream_id("no-such-stream");
  ASSERT_TRUE(b.send_measurement(measurement));
  const auto refused = b.next_measurement_status("no-such-stream", 20s);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->status(), "unknown_stream");
  EXPECT_EQ(refused->requester(), b.requester_id());

  // Late deliveries of the others' answers would arrive within this.
  std::this_thread::sleep_for(500ms);
  const dds::Controller::Deliveries of_a = a.deliveries();
  const dds::Controller::Deliveries of_b = b.deliveries();
  const dds::Controller::Deliveries of_plain = plain.deliveries();
  EXPECT_EQ(of_a.commands, 5u);
  EXPECT_EQ(of_a.results, 1u);
  EXPECT_EQ(of_a.measurement_statuses, 0u);
  EXPECT_EQ(of_b.commands, 3u);
  EXPECT_EQ(of_b.results, 0u);
  EXPECT_EQ(of_b.measurement_statuses, 1u);
  // Without a filter every answer on the domain arrives, as before filters existed.
  EXPECT_EQ(of_plain.commands, 5u + 3u + 2u);
  EXPECT_EQ(of_plain.results, 1u);
  EXPECT_EQ(of_plain.measurement_statuses, 1u);
}

}  // namespace
}  // namespace quell::testing
