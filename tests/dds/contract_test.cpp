// The stream contract as proto/quell.idl's comments state it, checked against the real service:
// command indexing and delay, the empty first answers, the end segment's answer, "closed",
// the look-ahead settings in options_json, and what waiting for the match before the first
// write buys. Each test fails if the service behaves differently from the comment.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <thread>

#include "dds_support.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/dds/convert.hpp"
#include "quell/plant.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// The x axis of the seed job: its plant (C1) and a smooth 1 mm move (cycloid, 0.1 s at 10 kHz)
// held at both ends.
const json& seed_x_plant() {
  static const json plant = load_job("seed_butterfly_job.json")["axes"][0]["plant"];
  return plant;
}

std::vector<double> smooth_move(std::size_t samples, std::size_t start, std::size_t length) {
  std::vector<double> x(samples, 0.0);
  for (std::size_t k = 0; k < samples; ++k) {
    if (k < start) continue;
    const double s = std::min(1.0, static_cast<double>(k - start) / static_cast<double>(length));
    x[k] = 1.0 * (s - std::sin(2 * std::numbers::pi * s) / (2 * std::numbers::pi));
  }
  return x;
}

dds::StreamAxis x_axis() {
  dds::StreamAxis axis;
  axis.name("x");
  axis.plant().push_back(dds::plant_from_c1(seed_x_plant(), ""));
  return axis;
}

// Segment `sequence` of `id`: one axis, samples [first, first + count) of `path`.
dds::TrajectorySegment segment_of(const std::string& id, std::uint64_t sequence,
                                  const std::vector<double>& path, std::size_t first,
                                  std::size_t count) {
  dds::TrajectorySegment s;
  s.stream_id(id);
  s.sequence_number(sequence);
  s.sample_time_s(1e-4);
  if (sequence == 0) s.axes().push_back(x_axis());
  s.samples().emplace_back(path.begin() + static_cast<long>(first),
                           path.begin() + static_cast<long>(first + count));
  s.end(first + count == path.size());
  return s;
}

// The seed x plant from rest at x_d(0), driven by `command`: its output per sample.
std::vector<double> simulate(const std::vector<double>& command) {
  const LinearSystem g =
      discretize_zoh(to_state_space(codec::plant_from_json(seed_x_plant()).model), 1e-4);
  Eigen::VectorXd state = Eigen::VectorXd::Zero(g.order());
  std::vector<double> output;
  const double u0 = command.front();
  for (double u : command) {
    output.push_back(u0 + g.C.dot(state) + g.D * (u - u0));
    state = g.A * state + g.B * (u - u0);
  }
  return output;
}

double rms(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

class DdsContract : public ::testing::Test {
 protected:
  virtual int domain() const = 0;
  virtual std::vector<std::string> serve_args() const { return {}; }

  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(dir_.path() / "data",
                                              dds_serve_args(domain(), serve_args()));
    ASSERT_TRUE(server_->started()) << server_->banner();
    controller_ = std::make_unique<dds::Controller>(controller_config(domain()));
    ASSERT_TRUE(controller_->wait_for_service(20s));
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
};

// A segment 0 with the typed look-ahead W, B (0: the default) and the seed x plant.
dds::TrajectorySegment first_segment(const std::string& id, const std::vector<double>& path,
                                     std::size_t count, int window, int commit) {
  dds::TrajectorySegment s = segment_of(id, 0, path, 0, count);
  s.lookahead().knot_spacing_samples(50);  // a support of 300 samples: W >= 301
  s.lookahead().window_samples(window);
  s.lookahead().commit_samples(commit);
  return s;
}

class DdsIndexing : public DdsContract {
 protected:
  int domain() const override { return 60; }

  // Streams `path` in segments of `size` with W = 500, B = 250, knots every 50 samples; checks
  // each answer against quell.idl's CommandSegment comment and returns the command.
  std::vector<double> stream(const std::string& id, const std::vector<double>& path,
                             std::size_t size, std::size_t expected_empty) {
    constexpr std::size_t kW = 500;
    std::vector<double> command;
    std::size_t received = 0, empty = 0;
    for (std::uint64_t seq = 0; received < path.size(); ++seq) {
      const std::size_t count = std::min(size, path.size() - received);
      dds::TrajectorySegment s = seq == 0 ? first_segment(id, path, count, kW, 250)
                                          : segment_of(id, seq, path, received, count);
      received += count;
      const dds::CommandSegment reply = exchange(s);
      EXPECT_EQ(reply.status(), s.end() ? "finished" : "ok") << reply.message();
      EXPECT_EQ(reply.sequence_number(), seq);
      EXPECT_EQ(reply.delay_samples(), static_cast<long>(kW));
      // Command sample i belongs to desired sample i: the answer continues where the last ended.
      EXPECT_EQ(reply.first_sample(), command.size()) << "segment " << seq;
      const std::size_t got = reply.commands().empty() ? 0 : reply.commands()[0].size();
      // Command sample i is released once desired sample i + W has arrived (all at the end).
      const std::size_t due = s.end() ? path.size() : (received > kW ? received - kW : 0);
      EXPECT_EQ(reply.first_sample() + got, due) << "segment " << seq;
      if (got == 0) ++empty;
      if (got > 0)
        command.insert(command.end(), reply.commands()[0].begin(), reply.commands()[0].end());
    }
    EXPECT_EQ(empty, expected_empty) << "segments of " << size << " with W 500";
    return command;
  }
};

TEST_F(DdsIndexing, CommandSampleIBelongsToDesiredSampleIAndIsReleasedWSamplesLater) {
  const std::vector<double> path = smooth_move(3000, 800, 1000);
  // W / S answers are empty when S divides W, floor(W / S) otherwise.
  const std::vector<double> command = stream("by-100", path, 100, 5);
  EXPECT_EQ(stream("by-200", path, 200, 2), command) << "the same command whatever the segments";
  ASSERT_EQ(command.size(), path.size());

  // Applied at its own index, the command makes the plant follow the path; treated as lagging
  // by delay_samples (applied W samples later) it is 0.05 s late on a 0.1 s move.
  const double tracking = rms(path, simulate(command));
  std::vector<double> late(500, command.front());
  late.insert(late.end(), command.begin(), command.end() - 500);
  const double uncompensated = rms(path, simulate(path));
  const double lagging = rms(path, simulate(late));
  EXPECT_LT(tracking, 0.2 * uncompensated) << tracking << " vs " << uncompensated;
  EXPECT_LT(tracking, 0.05 * lagging) << tracking << " vs " << lagging;
}

class DdsEndSegment : public DdsContract {
 protected:
  int domain() const override { return 61; }
};

TEST_F(DdsEndSegment, TheAnswerToTheEndSegmentCarriesTheRestOfTheCommand) {
  const std::vector<double> path = smooth_move(2600, 300, 1000);
  // Default W 2000: the answers to segments 0 and 1 (1000 and 2000 samples received) are
  // empty; the answer to the end segment holds all 2600 command samples.
  for (std::uint64_t seq = 0; seq < 3; ++seq) {
    const std::size_t first = seq * 1000;
    const dds::CommandSegment reply =
        exchange(segment_of("tail", seq, path, first, std::min<std::size_t>(1000, 2600 - first)));
    EXPECT_EQ(reply.delay_samples(), 2000);
    EXPECT_EQ(reply.first_sample(), 0u);
    const std::size_t got = reply.commands().empty() ? 0 : reply.commands()[0].size();
    EXPECT_EQ(reply.status(), seq == 2 ? "finished" : "ok") << reply.message();
    EXPECT_EQ(got, seq == 2 ? 2600u : 0u) << "segment " << seq;
  }
  // A stream of one segment that is also the end: its one answer is the whole command.
  const dds::CommandSegment reply = exchange(segment_of("single", 0, path, 0, path.size()));
  EXPECT_EQ(reply.status(), "finished") << reply.message();
  ASSERT_EQ(reply.commands().size(), 1u);
  EXPECT_EQ(reply.commands()[0].size(), path.size());
}

class DdsClosed : public DdsContract {
 protected:
  int domain() const override { return 62; }
  std::vector<std::string> serve_args() const override { return {"--dds-stream-timeout", "1"}; }
};

TEST_F(DdsClosed, ASilentStreamIsClosedUnaskedWithTheNextSequenceNumberAndItsDelay) {
  const std::vector<double> path = smooth_move(2000, 100, 500);
  EXPECT_EQ(exchange(first_segment("quiet", path, 200, 500, 250)).status(), "ok");
  const dds::CommandSegment second = exchange(segment_of("quiet", 1, path, 200, 600));
  EXPECT_EQ(second.status(), "ok") << second.message();
  EXPECT_EQ(second.commands()[0].size(), 300u);  // 800 received - W
  // Nothing for 1 s: "closed" arrives without a segment to answer.
  const auto closed = controller_->next_command("quiet", 10s);
  ASSERT_TRUE(closed.has_value()) << "no close notice";
  EXPECT_EQ(closed->status(), "closed");
  EXPECT_EQ(closed->message(), "timeout");
  EXPECT_EQ(closed->sequence_number(), 2u) << "the segment it was waiting for";
  EXPECT_EQ(closed->first_sample(), 300u) << "the command samples sent before";
  EXPECT_EQ(closed->delay_samples(), 500);
  EXPECT_TRUE(closed->commands().empty()) << "the rest of the command is not sent";
  // The stream is gone: its next segment is unknown, like any error before a stream is set up
  // with delay 0.
  const dds::CommandSegment after = exchange(segment_of("quiet", 2, path, 800, 200));
  EXPECT_EQ(after.status(), "unknown_stream");
  EXPECT_EQ(after.error_field(), "sequence_number");
  EXPECT_EQ(after.delay_samples(), 0);

  // An invalid segment 0 sets nothing up: delay 0. An error on an open stream: its delay.
  dds::TrajectorySegment bad = first_segment("errors", path, 100, 500, 250);
  bad.sample_time_s(0);
  for (const char* field : {"sample_time_s", "samples[0][0]"}) {
    const dds::CommandSegment refused = exchange(bad);
    EXPECT_EQ(refused.status(), "invalid");
    EXPECT_EQ(refused.error_field(), field);
    EXPECT_EQ(refused.delay_samples(), 0);
    EXPECT_EQ(exchange(segment_of("errors", 3, path, 300, 100)).delay_samples(), 0);
    bad.sample_time_s(1e-4);
    bad.samples()[0][0] = std::nan("");
  }
  EXPECT_EQ(exchange(first_segment("errors", path, 100, 500, 250)).status(), "ok");
  dds::TrajectorySegment nan = segment_of("errors", 1, path, 100, 100);
  nan.samples()[0][7] = std::nan("");
  const dds::CommandSegment refused = exchange(nan);
  EXPECT_EQ(refused.status(), "invalid");
  EXPECT_EQ(refused.error_field(), "samples[0][7]");
  EXPECT_EQ(refused.delay_samples(), 500);
  const dds::CommandSegment gap = exchange(segment_of("errors", 4, path, 100, 100));
  EXPECT_EQ(gap.status(), "out_of_order");
  EXPECT_EQ(gap.delay_samples(), 500);
}

class DdsWriterGone : public DdsContract {
 protected:
  int domain() const override { return 64; }
};

TEST_F(DdsWriterGone, AStreamWhoseWriterLeavesIsClosedUnasked) {
  const std::vector<double> path = smooth_move(2000, 100, 500);
  // A reader without a content filter (as a client written from the IDL alone) sees every
  // stream's answers; controller_, which filters on its own participant, would not.
  dds::Controller watcher(controller_config(domain()), {.content_filter = false});
  ASSERT_TRUE(watcher.wait_for_service(20s));
  auto leaver = std::make_unique<dds::Controller>(controller_config(domain()));
  ASSERT_TRUE(leaver->wait_for_service(20s));
  ASSERT_TRUE(leaver->send_segment(first_segment("leaver", path, 700, 500, 250)));
  ASSERT_TRUE(leaver->next_command("leaver", 20s).has_value());
  leaver.reset();  // its trajectory writer is unmatched
  const auto first = watcher.next_command("leaver", 10s);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->status(), "ok");
  const auto closed = watcher.next_command("leaver", 15s);
  ASSERT_TRUE(closed.has_value()) << "no close notice";
  EXPECT_EQ(closed->status(), "closed");
  EXPECT_EQ(closed->message(), "controller_left");
  EXPECT_EQ(closed->sequence_number(), 1u);
  EXPECT_EQ(closed->first_sample(), 200u);
  EXPECT_EQ(closed->delay_samples(), 500);
}

class DdsLookaheadOptions : public DdsContract {
 protected:
  int domain() const override { return 65; }

  dds::CommandSegment open(const std::string& options, int window, int commit) {
    dds::TrajectorySegment s =
        first_segment("la-" + std::to_string(++streams_), path_, path_.size(), window, commit);
    s.options_json(options);
    return exchange(s);
  }
  void expect_refused(const dds::CommandSegment& reply, const std::string& field,
                      const std::string& message_part) {
    EXPECT_EQ(reply.status(), "invalid");
    EXPECT_EQ(reply.error_field(), field) << reply.message();
    EXPECT_NE(reply.message().find(message_part), std::string::npos) << reply.message();
    EXPECT_EQ(reply.delay_samples(), 0);
  }

  std::vector<double> path_ = smooth_move(100, 10, 50);
  int streams_ = 0;
};

TEST_F(DdsLookaheadOptions, OptionsJsonGivesBothWindowAndCommitOrNeither) {
  // Accepted: both in options_json; both typed; W typed with the default B (1000 <= W).
  dds::CommandSegment reply = open(
      R"({"lookahead": {"mode": "limited", "window_samples": 800, "commit_samples": 400}})", 0, 0);
  EXPECT_EQ(reply.status(), "finished") << reply.error_field() << ": " << reply.message();
  EXPECT_EQ(reply.delay_samples(), 800);
  reply = open("", 800, 400);
  EXPECT_EQ(reply.status(), "finished") << reply.error_field() << ": " << reply.message();
  EXPECT_EQ(reply.delay_samples(), 800);
  reply = open("", 3000, 0);
  EXPECT_EQ(reply.status(), "finished") << reply.error_field() << ": " << reply.message();
  EXPECT_EQ(reply.delay_samples(), 3000);

  // Refused: one of them alone in options_json, whether or not the other is typed.
  const std::string both = "gives both window_samples and commit_samples";
  expect_refused(open(R"({"lookahead": {"mode": "limited", "window_samples": 800}})", 0, 0),
                 "options_json.lookahead.commit_samples", both);
  expect_refused(open(R"({"lookahead": {"mode": "limited", "commit_samples": 400}})", 0, 0),
                 "options_json.lookahead.window_samples", both);
  expect_refused(open(R"({"lookahead": {"mode": "limited", "window_samples": 800}})", 0, 400),
                 "options_json.lookahead.commit_samples", both);
  // A value in both places; B above W; the default B above a typed W.
  expect_refused(
      open(R"({"lookahead": {"mode": "limited", "window_samples": 800, "commit_samples": 400}})",
           800, 0),
      "lookahead.window_samples", "is also given in options_json.lookahead.window_samples");
  expect_refused(
      open(R"({"lookahead": {"mode": "limited", "window_samples": 800, "commit_samples": 900}})", 0,
           0),
      "options_json.lookahead.commit_samples", "from 1 to 800, got 900");
  expect_refused(open("", 800, 0), "lookahead.commit_samples",
                 "is 0, and its default 1000 is more than window_samples 800");
}

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values.empty() ? 0.0 : values[values.size() / 2];
}

// quell.idl TrajectorySegment: wait for the match before the first write. Measured here: a
// new controller that writes segment 0 at once mostly loses it (its volatile writer had not
// matched the service's reader yet: the segment is never answered); one that waits
// (Controller::wait_for_service) loses nothing, and its first answer takes a few ms more than
// later ones while the service matches its reply writer to the new reader (~1 ms once it has).
class DdsFirstWrite : public DdsContract {
 protected:
  int domain() const override { return 63; }
};

TEST_F(DdsFirstWrite, AfterTheMatchNothingIsLostAndTheFirstAnswerIsFast) {
  const std::vector<double> path = smooth_move(100, 10, 50);
  enum Mode { kAtOnce, kMatched, kSettled };
  constexpr int kRounds = 6;
  std::vector<double> ms[3];
  int lost = 0;
  for (int round = 0; round < 3 * kRounds; ++round) {
    const Mode mode = static_cast<Mode>(round % 3);
    const std::string id = "first-" + std::to_string(round);
    dds::Controller controller(controller_config(domain()));
    if (mode != kAtOnce) {
      ASSERT_TRUE(controller.wait_for_service(20s));
    }
    if (mode == kSettled) std::this_thread::sleep_for(100ms);
    const Clock::time_point sent = Clock::now();
    ASSERT_TRUE(controller.send_segment(segment_of(id, 0, path, 0, path.size())));
    Clock::time_point arrived;
    const auto reply = controller.next_command(id, mode == kAtOnce ? 1s : 10s, &arrived);
    if (!reply) {
      ASSERT_EQ(mode, kAtOnce) << id << ": segment 0 written after the match was not answered";
      ++lost;
      continue;
    }
    EXPECT_EQ(reply->status(), "finished") << reply->message();
    ms[mode].push_back(std::chrono::duration<double, std::milli>(arrived - sent).count());
  }
  std::printf(
      "first answer of a new controller: written at once %d of %d lost (answered: p50 %.2f "
      "ms); after wait_for_service none lost, p50 %.2f ms, max %.2f ms; 100 ms later p50 %.2f "
      "ms, max %.2f ms\n",
      lost, kRounds, median(ms[kAtOnce]), median(ms[kMatched]),
      *std::max_element(ms[kMatched].begin(), ms[kMatched].end()), median(ms[kSettled]),
      *std::max_element(ms[kSettled].begin(), ms[kSettled].end()));
  // 1-5 ms on an idle machine; the bound leaves room for a loaded one.
  EXPECT_LT(median(ms[kMatched]), 20.0);
  EXPECT_LT(median(ms[kSettled]), 10.0);
}

}  // namespace
}  // namespace quell::testing
