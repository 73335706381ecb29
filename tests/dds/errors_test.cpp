// Malformed trajectory segments: each class gets an error status naming the field, the stream
// (and every other stream) goes on.
#include <gtest/gtest.h>

#include <limits>

#include "dds_support.hpp"
#include "quell/dds/convert.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

class DdsSegmentErrors : public ::testing::Test {
 protected:
  // Each test its own domain: ctest runs tests in parallel, and two services on one domain
  // would both answer each controller (replies arrived twice, shifted by one).
  virtual int domain() const { return 50; }

  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(dir_.path() / "data", dds_serve_args(domain()));
    ASSERT_TRUE(server_->started()) << server_->banner();
    controller_ = std::make_unique<dds::Controller>(controller_config(domain()));
    ASSERT_TRUE(controller_->wait_for_service(20s));
    const json job = load_job("seed_butterfly_job.json");
    for (const json& axis : job["axes"]) {
      dds::StreamAxis declared;
      declared.name(axis["name"]);
      declared.plant().push_back(dds::plant_from_c1(axis["plant"], ""));
      axes_.push_back(declared);
    }
  }

  // Segment `sequence` of `id` with `samples` zeros per axis.
  dds::TrajectorySegment segment(const std::string& id, std::uint64_t sequence,
                                 std::size_t samples = 100) const {
    dds::TrajectorySegment s;
    s.stream_id(id);
    s.sequence_number(sequence);
    s.sample_time_s(1e-4);
    if (sequence == 0) s.axes(axes_);
    for (std::size_t a = 0; a < axes_.size(); ++a) s.samples().emplace_back(samples, 0.0);
    return s;
  }

  dds::CommandSegment exchange(const dds::TrajectorySegment& s) {
    EXPECT_TRUE(controller_->send_segment(s));
    const auto reply = controller_->next_command(s.stream_id(), 30s);
    if (!reply) {
      ADD_FAILURE() << "no reply for " << s.stream_id() << " #" << s.sequence_number();
      return {};
    }
    return *reply;
  }

  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<dds::Controller> controller_;
  std::vector<dds::StreamAxis> axes_;
};

TEST_F(DdsSegmentErrors, EachMalformedClassGetsItsStatusAndTheStreamGoesOn) {
  // A segment of a stream that never started.
  dds::CommandSegment reply = exchange(segment("nobody", 3));
  EXPECT_EQ(reply.status(), "unknown_stream");

  // Segment 0 naming a plant the service does not have: refused, may be sent again.
  dds::TrajectorySegment first = segment("s", 0);
  first.axes()[1].plant().clear();
  first.axes()[1].plant_id("no-such-plant");
  reply = exchange(first);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "axes[1].plant_id");
  EXPECT_NE(reply.message().find("no-such-plant"), std::string::npos) << reply.message();

  // Settings that do not validate.
  first = segment("s", 0);
  first.options_json(R"({"spline": {"degree": 12}})");
  reply = exchange(first);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "options_json.spline.degree");

  // Typed look-ahead settings: out of range for core, or given twice.
  first = segment("s", 0);
  first.lookahead().window_samples(10);
  reply = exchange(first);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "lookahead.window_samples") << reply.message();
  first = segment("s", 0);
  first.lookahead().degree(3);
  first.options_json(R"({"spline": {"degree": 5}})");
  reply = exchange(first);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "lookahead.degree") << reply.message();

  // Now a good segment 0.
  reply = exchange(segment("s", 0));
  EXPECT_EQ(reply.status(), "ok") << reply.error_field() << ": " << reply.message();
  EXPECT_EQ(reply.delay_samples(), 2000);

  // Wrong lengths: axes of different lengths, or a missing axis.
  dds::TrajectorySegment bad = segment("s", 1);
  bad.samples()[1].pop_back();
  reply = exchange(bad);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "samples[1]");
  bad = segment("s", 1);
  bad.samples().pop_back();
  reply = exchange(bad);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "samples");

  // NaN.
  bad = segment("s", 1);
  bad.samples()[0][3] = std::numeric_limits<double>::quiet_NaN();
  reply = exchange(bad);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "samples[0][3]");

  // A changed sample time.
  bad = segment("s", 1);
  bad.sample_time_s(2e-4);
  reply = exchange(bad);
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "sample_time_s");

  // Out of order: a gap and a repeat.
  reply = exchange(segment("s", 5));
  EXPECT_EQ(reply.status(), "out_of_order");
  EXPECT_EQ(reply.message(), "expected 1, got 5");
  reply = exchange(segment("s", 0));
  EXPECT_EQ(reply.status(), "out_of_order");

  // The stream still expects segment 1 and finishes normally.
  reply = exchange(segment("s", 1));
  EXPECT_EQ(reply.status(), "ok") << reply.message();
  dds::TrajectorySegment last = segment("s", 2);
  last.end(true);
  reply = exchange(last);
  EXPECT_EQ(reply.status(), "finished") << reply.message();
  // 3 accepted segments of 100 samples: every command sample has been sent by now.
  std::size_t samples = reply.first_sample();
  if (!reply.commands().empty()) samples += reply.commands()[0].size();
  EXPECT_EQ(samples, 300u);

  // After the end the id is free: more segments are unknown.
  reply = exchange(segment("s", 3));
  EXPECT_EQ(reply.status(), "unknown_stream");

  // /metrics counts every reply above by status (tallied by hand from this test).
  const std::string metrics = server_->get("/metrics").body;
  for (const char* line :
       {"quell_dds_segments_total{status=\"unknown_stream\"} 2\n",
        "quell_dds_segments_total{status=\"invalid\"} 8\n",
        "quell_dds_segments_total{status=\"out_of_order\"} 2\n",
        "quell_dds_segments_total{status=\"ok\"} 2\n",
        "quell_dds_segments_total{status=\"finished\"} 1\n", "quell_dds_streams_open 0\n"}) {
    EXPECT_NE(metrics.find(line), std::string::npos) << line << " in\n" << metrics;
  }
}

class DdsSegmentLimits : public DdsSegmentErrors {
 protected:
  int domain() const override { return 53; }
};

TEST_F(DdsSegmentLimits, InfeasibleLimitsEndTheStreamWithAStatus) {
  // 1 mm in 10 ms needs ~100 mm/s; a 1 mm/s command limit cannot be met.
  dds::TrajectorySegment first = segment("limited", 0, 2000);
  for (auto& axis : first.samples()) {
    for (std::size_t k = 0; k < axis.size(); ++k)
      axis[k] = k < 100 ? 0.01 * static_cast<double>(k) : 1.0;
  }
  first.options_json(R"({"limits": {"command": {"velocity": 1}}})");
  first.end(true);
  const dds::CommandSegment reply = exchange(first);
  EXPECT_EQ(reply.status(), "infeasible") << reply.message();
  EXPECT_FALSE(reply.message().empty());
  EXPECT_TRUE(reply.commands().empty()) << "no command that violates the limit";
}

}  // namespace
}  // namespace quell::testing
