// write_gcode: time-stepped G1 moves within the chord tolerance, F from length / time, dwells,
// E-only moves, passthrough commands on their samples; re-read with the reader.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "quell/gcode_writer.hpp"
#include "quell/toolpath.hpp"
#include "support/toolpath_timing.hpp"

namespace quell {
namespace {

constexpr double kTs = 0.001;

/// Times at which the re-read moves end, each taking length / F (E-only: |dE| / F) or its dwell.
std::vector<double> end_times(const Toolpath& path) {
  std::vector<double> t{0};
  for (std::size_t i = 1; i < path.moves.size(); ++i) {
    t.push_back(t.back() + testing::move_duration(path.moves[i]));
  }
  return t;
}

TEST(GcodeWriter, CircleWithinToleranceOnWholeSamples) {
  // A circle of radius 10 in 1 s, 1001 samples; then 0.2 s still; then E alone 1 mm in 0.1 s.
  const int n = 1001, still = 200, extrude = 100;
  GcodeWriterInput in;
  in.sample_time_s = kTs;
  in.chord_tolerance_mm = 0.002;
  in.axes = {{'X', Eigen::VectorXd(n + still + extrude)},
             {'Y', Eigen::VectorXd(n + still + extrude)},
             {'E', Eigen::VectorXd(n + still + extrude)}};
  for (int k = 0; k < n + still + extrude; ++k) {
    const double phi = 2 * std::numbers::pi * std::min(k, n - 1) / (n - 1);
    in.axes[0].position(k) = 10 * std::cos(phi);
    in.axes[1].position(k) = 10 * std::sin(phi);
    in.axes[2].position(k) = k < n + still ? 0.0 : (k - (n + still - 1)) * 0.01;
  }
  in.passthrough = {{500, "M106 S255"}};
  in.header = {"a test"};
  GcodeWriterSummary summary;
  const std::string text = write_gcode(in, &summary);
  // Chord tolerance 2 um on radius 10: a chord of 2 sqrt(2 R tol) = 0.4 mm = 6.3 samples at
  // 62.8 mm/s; so about 1000 / 6 moves on the circle.
  EXPECT_GT(summary.moves, 100u);
  EXPECT_LT(summary.moves, 250u);
  EXPECT_LE(summary.max_deviation_mm, in.chord_tolerance_mm);
  EXPECT_GE(summary.dwells, 1u);
  EXPECT_NE(text.find("; a test\n"), std::string::npos);
  EXPECT_NE(text.find("\nM106 S255\n"), std::string::npos);

  const Toolpath back = read_gcode(text);
  const std::vector<double> t = end_times(back);
  for (double time : t) ASSERT_NEAR(time / kTs, std::round(time / kTs), 1e-6) << time;
  EXPECT_NEAR(t.back(), (n + still + extrude - 1) * kTs, 1e-9);
  // The M106 stands before the move that starts at sample 500.
  const PassthroughCommand& fan = back.passthrough.back();
  ASSERT_EQ(fan.text, "M106 S255");
  EXPECT_NEAR(t[fan.before_move - 1], 500 * kTs, 1e-9);
  // Every sample within the tolerance of the replay at its own time.
  std::size_t j = 1;
  for (int k = 0; k < n + still + extrude; ++k) {
    const double time = k * kTs;
    while (j + 1 < t.size() && t[j] < time - 1e-12) ++j;
    const ToolpathMove& m = back.moves[j];
    const double f =
        t[j] > t[j - 1] ? std::clamp((time - t[j - 1]) / (t[j] - t[j - 1]), 0.0, 1.0) : 1.0;
    const double x = m.start[0] + f * (m.end[0] - m.start[0]);
    const double y = m.start[1] + f * (m.end[1] - m.start[1]);
    const double e = m.start[3] + f * (m.end[3] - m.start[3]);
    ASSERT_LE(std::hypot(x - in.axes[0].position(k), y - in.axes[1].position(k)),
              in.chord_tolerance_mm + 2e-6)
        << k;
    ASSERT_LE(std::abs(e - in.axes[2].position(k)), in.chord_tolerance_mm + 2e-6) << k;
  }
}

TEST(GcodeWriter, RefusesBadInput) {
  GcodeWriterInput in;
  in.sample_time_s = kTs;
  EXPECT_THROW(write_gcode(in), std::invalid_argument);  // no axes
  in.axes = {{'X', Eigen::VectorXd::Zero(3)}, {'Y', Eigen::VectorXd::Zero(4)}};
  EXPECT_THROW(write_gcode(in), std::invalid_argument);  // unequal lengths
  in.axes[1].position = Eigen::VectorXd::Zero(3);
  in.chord_tolerance_mm = 0;
  EXPECT_THROW(write_gcode(in), std::invalid_argument);
}

}  // namespace
}  // namespace quell
