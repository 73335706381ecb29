// Content-filtered replies: a controller's readers of quell/results, quell/commands and
// quell/measurement_status take only the answers to its own participant (requester), while a
// client without a filter (written from the IDL alone) still gets everything, its own too.
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <sstream>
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

// Results of the full seed job (~320 KB each) are sent in fragments: with Fast DDS's
// writer-side filtering and two filtered readers matched, none reached its requester.
TEST(DdsContentFilter, FragmentedResultsReachTheirFilteredRequesters) {
  const int domain = 76;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller a(controller_config(domain));
  dds::Controller b(controller_config(domain));
  for (dds::Controller* c : {&a, &b}) ASSERT_TRUE(c->wait_for_service(20s));
  const json job = load_job("seed_butterfly_job.json");
  for (auto& [name, controller] : {std::pair{"for-a", &a}, std::pair{"for-b", &b}}) {
    ASSERT_TRUE(controller->send_request(dds::request_from_c2(job, name)));
    const auto result = controller->wait_for_result(name, 60s);
    ASSERT_TRUE(result.has_value()) << name;
    EXPECT_EQ(result->status(), "succeeded") << result->error_message();
    ASSERT_EQ(result->axes().size(), 2u);
    EXPECT_EQ(result->axes()[0].command().size(), job["axes"][0]["desired"].size());
  }
  EXPECT_EQ(a.deliveries().results, 1u);
  EXPECT_EQ(b.deliveries().results, 1u);
}

// Bytes through the loopback interface so far (this network namespace).
std::uint64_t loopback_bytes() {
  std::ifstream dev("/proc/net/dev");
  std::string line;
  while (std::getline(dev, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string name = line.substr(0, colon);
    name.erase(0, name.find_first_not_of(' '));
    if (name != "lo") continue;
    std::istringstream counters(line.substr(colon + 1));
    std::uint64_t received = 0;
    counters >> received;
    return received;
  }
  return 0;
}

// A measurement, not a check (other processes' loopback traffic counts too): run alone with
// --gtest_also_run_disabled_tests. Controller b uses UDP only (no shared memory), so what the
// service sends it crosses the loopback interface, while a's answers go through shared
// memory. Measured (5 results of the seed job, 1.6 MB): 1.80 MB crossed without a filter on b,
// 1.90 MB with one (b took none of them): the filter spares b's application, not the
// transport, since the service's writers do not filter (participant.cpp says why). With
// writer-side filtering on, 5 small results (164 KB) crossed as 170 KB without a filter and
// 3 KB with one.
TEST(DdsContentFilter, DISABLED_MeasureWriterSideFiltering) {
  const int domain = 77;
  TempDir dir;
  // The loopback profile without shared memory, in a copy of the QoS file.
  std::string qos = read_text(QUELL_QOS_FILE);
  const std::string shm = "<transport_id>quell_shm</transport_id>";
  const auto at = qos.find(shm, qos.find("<participant profile_name=\"quell_loopback\">"));
  ASSERT_NE(at, std::string::npos);
  std::string udp_only = qos.substr(qos.find("<participant profile_name=\"quell_loopback\">"));
  udp_only = udp_only.substr(0, udp_only.find("</participant>") + 14);
  udp_only.replace(udp_only.find("quell_loopback"), 14, "quell_udp_only");
  udp_only.erase(udp_only.find(shm), shm.size());
  qos.insert(qos.find("<participant profile_name=\"quell_loopback\">"), udp_only + "\n");
  const fs::path qos_file = dir.path() / "qos.xml";
  std::ofstream(qos_file) << qos;

  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();
  dds::Controller a(controller_config(domain));
  ASSERT_TRUE(a.wait_for_service(20s));
  const json job = load_job("seed_butterfly_job.json");
  for (const bool filter : {false, true}) {
    dds::DdsConfig config = controller_config(domain);
    config.qos_file = qos_file;
    config.participant_profile = "quell_udp_only";
    dds::Controller b(config, {.content_filter = filter});
    ASSERT_TRUE(b.wait_for_service(20s));
    std::this_thread::sleep_for(500ms);
    const std::uint64_t before = loopback_bytes();
    std::uint64_t payload = 0;
    for (int r = 0; r < 5; ++r) {
      const std::string id = std::string(filter ? "filtered-" : "plain-") + std::to_string(r);
      ASSERT_TRUE(a.send_request(dds::request_from_c2(job, id)));
      const auto result = a.wait_for_result(id, 60s);
      ASSERT_TRUE(result.has_value());
      for (const auto& axis : result->axes()) {
        payload += 8 * (axis.command().size() + axis.predicted_output().size() +
                        axis.control_points().size());
      }
    }
    std::this_thread::sleep_for(500ms);
    const std::uint64_t crossed = loopback_bytes() - before;
    std::cout << (filter ? "with" : "without") << " a filter on b: " << crossed
              << " bytes over loopback for " << payload << " bytes of a's results; b took "
              << b.deliveries().results << " results\n";
    EXPECT_GT(crossed, payload);  // reader-side filtering: the bytes still arrive
    EXPECT_EQ(b.deliveries().results, filter ? 0u : 5u);
  }
}

}  // namespace
}  // namespace quell::testing
