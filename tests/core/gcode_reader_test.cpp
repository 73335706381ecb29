// The G-code reader: words, modes, exact arc and helix geometry, refusals with line and word.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "quell/toolpath.hpp"
#include "slicer_data.hpp"

namespace quell {
namespace {

constexpr double kPi = std::numbers::pi;

using testing::slicer_file;

/// The error a program gets; fails the test when it is accepted.
GcodeError refusal(const std::string& program, const GcodeReadOptions& options = {}) {
  try {
    read_gcode(program, options);
  } catch (const GcodeError& error) {
    return error;
  }
  ADD_FAILURE() << "accepted: " << program;
  return GcodeError("", 0, "", "");
}

TEST(GcodeReader, ReadsTheSlic3rDisc) {
  const Toolpath path = read_gcode(slicer_file());
  // grep -cE "^G1 [XYZE]" disc.gcode, and the two G28 (rapids to machine.home).
  ASSERT_EQ(path.moves.size(), 319u);
  EXPECT_TRUE(path.axis_used[0] && path.axis_used[1] && path.axis_used[2] && path.axis_used[3]);
  // Net extrusion in machine coordinates (G92 E0 keeps the machine's E continuous): 11.46826
  // mm, from the file by the Python one-liner in tests/data/slicer/README.md.
  EXPECT_NEAR(path.moves.back().end[3], 11.46826, 1e-9);
  std::vector<std::string> carried;
  for (const PassthroughCommand& c : path.passthrough) carried.push_back(c.text);
  for (const char* expected : {"M107", "M104 S200", "G28", "M109 S200", "M140 S0", "M84", "G28 x"})
    EXPECT_NE(std::find(carried.begin(), carried.end(), expected), carried.end()) << expected;
  ASSERT_FALSE(path.notes.empty());
  EXPECT_NE(path.notes.front().find("G28 at line 11"), std::string::npos) << path.notes.front();
  // The first perimeter point, line 24 of the file: G1 X46.859 Y46.859 F7800.000.
  const auto first = std::find_if(path.moves.begin(), path.moves.end(),
                                  [](const ToolpathMove& m) { return m.line == 24; });
  ASSERT_NE(first, path.moves.end());
  EXPECT_DOUBLE_EQ(first->end[0], 46.859);
  EXPECT_DOUBLE_EQ(first->end[2], 0.2);
  EXPECT_DOUBLE_EQ(first->feed_mm_s, 7800.0 / 60);
}

TEST(GcodeReader, QuarterCircleClockwiseFromCentreOffsets) {
  // From (0, 10) clockwise about (0, 0) to (10, 0): radius 10, sweep -pi/2, length 5 pi.
  const Toolpath path = read_gcode("G0 X0 Y10\nG2 X10 Y0 I0 J-10 F600\n");
  ASSERT_EQ(path.moves.size(), 2u);
  const ArcGeometry& arc = *path.moves[1].arc;
  EXPECT_NEAR(arc.radius, 10, 1e-12);
  EXPECT_NEAR(arc.sweep, -kPi / 2, 1e-12);
  EXPECT_NEAR(arc.length(), 5 * kPi, 1e-12);
  // Halfway: (10 cos 45 deg, 10 sin 45 deg).
  EXPECT_NEAR(arc.at(0.5).x(), 10 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(arc.at(0.5).y(), 10 / std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(path.moves[1].feed_mm_s, 10);
}

TEST(GcodeReader, RadiusFormBothSides) {
  // (10, 0) to (0, 10) counter-clockwise: R 10 is the quarter about (0, 0); R -10 the
  // three-quarter turn about (10, 10) (both centres 10 from each end point).
  const Toolpath shorter = read_gcode("G0 X10 Y0\nG3 X0 Y10 R10 F60\n");
  const ArcGeometry& a = *shorter.moves[1].arc;
  EXPECT_NEAR(a.center.x(), 0, 1e-12);
  EXPECT_NEAR(a.center.y(), 0, 1e-12);
  EXPECT_NEAR(a.sweep, kPi / 2, 1e-12);
  const Toolpath longer = read_gcode("G0 X10 Y0\nG3 X0 Y10 R-10 F60\n");
  const ArcGeometry& b = *longer.moves[1].arc;
  EXPECT_NEAR(b.center.x(), 10, 1e-12);
  EXPECT_NEAR(b.center.y(), 10, 1e-12);
  EXPECT_NEAR(b.sweep, 3 * kPi / 2, 1e-12);
  // G2 R10 goes the other way round the short side: centre (10, 10), sweep -pi/2.
  const Toolpath c_path =
      read_gcode("G0 X10 Y0\nG2 X0 Y10 R10 F60\n");  // kept: the arc lives in it
  const ArcGeometry& c = *c_path.moves[1].arc;
  EXPECT_NEAR(c.center.x(), 10, 1e-12);
  EXPECT_NEAR(c.center.y(), 10, 1e-12);
  EXPECT_NEAR(c.sweep, -kPi / 2, 1e-12);
}

TEST(GcodeReader, FullCircleAndHelix) {
  // End point = start point with I J: a full turn, clockwise.
  const Toolpath full_path =
      read_gcode("G0 X10 Y0\nG2 X10 Y0 I-10 J0 F60\n");  // kept: the arc lives in it
  const ArcGeometry& full = *full_path.moves[1].arc;
  EXPECT_NEAR(full.sweep, -2 * kPi, 1e-12);
  EXPECT_NEAR(full.length(), 20 * kPi, 1e-12);
  // Helix: two counter-clockwise turns (P2) of radius 10 rising 5 mm: length
  // sqrt((2 * 2 pi * 10)^2 + 5^2); a quarter of the way: angle pi, height 1.25.
  const Toolpath helix = read_gcode("G0 X10 Y0 Z0\nG3 X10 Y0 Z5 I-10 J0 P2 F60\n");
  const ArcGeometry& h = *helix.moves[1].arc;
  EXPECT_NEAR(h.sweep, 4 * kPi, 1e-12);
  EXPECT_NEAR(h.rise, 5, 1e-12);
  EXPECT_NEAR(h.length(), std::hypot(40 * kPi, 5.0), 1e-12);
  EXPECT_NEAR(h.at(0.25).x(), -10, 1e-12);
  EXPECT_NEAR(h.at(0.25).y(), 0, 1e-12);
  EXPECT_NEAR(h.at(0.25).z(), 1.25, 1e-12);
}

TEST(GcodeReader, ArcPlanesG18AndG19) {
  // G18 (ZX, seen from +Y): X10 -> Z10 counter-clockwise about (0, 0, 0) is 3/4 of a turn
  // through Z = -10 (a third of the way: angle pi from +X in (Z, X) coordinates).
  const Toolpath zx_path =
      read_gcode("G18\nG0 X10 Y0 Z0\nG3 X0 Z10 I-10 K0 F60\n");  // kept: the arc lives in it
  const ArcGeometry& zx = *zx_path.moves[1].arc;
  EXPECT_NEAR(zx.sweep, 3 * kPi / 2, 1e-12);
  EXPECT_NEAR(zx.at(1.0 / 3).z(), -10, 1e-12);
  EXPECT_NEAR(zx.at(1.0 / 3).x(), 0, 1e-12);
  // G19 (YZ, seen from +X): Y10 -> Z10 counter-clockwise is a quarter turn through
  // (Y, Z) = (7.07, 7.07).
  const Toolpath yz_path =
      read_gcode("G19\nG0 X0 Y10 Z0\nG3 Y0 Z10 J-10 K0 F60\n");  // kept: the arc lives in it
  const ArcGeometry& yz = *yz_path.moves[1].arc;
  EXPECT_NEAR(yz.sweep, kPi / 2, 1e-12);
  EXPECT_NEAR(yz.at(0.5).y(), 10 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(yz.at(0.5).z(), 10 / std::sqrt(2.0), 1e-12);
}

TEST(GcodeReader, UnitsDistanceModesOffsetsDwell) {
  const Toolpath path = read_gcode(
      "G20\nG0 X1 ; one inch\nG21\nG91\nG0 X5\nG90\nG92 X0\nG0 X1\n"
      "N40 G1 Y2 (a comment) F120 ; and a tail\nG4 P500\nG4 S2\nM83\nG1 E1\nG1 E1\n");
  ASSERT_EQ(path.moves.size(), 8u);
  EXPECT_DOUBLE_EQ(path.moves[0].end[0], 25.4);
  EXPECT_DOUBLE_EQ(path.moves[1].end[0], 30.4);  // G91: 5 mm further
  EXPECT_DOUBLE_EQ(path.moves[2].end[0], 31.4);  // G92 X0 at 30.4, then X1
  EXPECT_DOUBLE_EQ(path.moves[3].end[1], 2);
  EXPECT_DOUBLE_EQ(path.moves[3].feed_mm_s, 2);  // F120 mm/min
  EXPECT_EQ(path.moves[3].line, 9);
  EXPECT_EQ(path.moves[4].kind, MoveKind::kDwell);
  EXPECT_DOUBLE_EQ(path.moves[4].dwell_s, 0.5);  // P: milliseconds (Marlin)
  EXPECT_DOUBLE_EQ(path.moves[5].dwell_s, 2);    // S: seconds
  EXPECT_DOUBLE_EQ(path.moves[7].end[3], 2);     // M83: relative E
}

TEST(GcodeReader, CarriesOtherWordsInOrder) {
  const Toolpath path = read_gcode(
      "M104 S200\nG0 X1\nM201 X1000 Y1000\nSET_VELOCITY_LIMIT ACCEL=500\nT1\nM117 Layer 1 ok\n"
      "G1 X2 F60\n");
  ASSERT_EQ(path.moves.size(), 2u);  // M201's X is its own parameter, not a move
  ASSERT_EQ(path.passthrough.size(), 5u);
  EXPECT_EQ(path.passthrough[0].text, "M104 S200");
  EXPECT_EQ(path.passthrough[0].before_move, 0u);
  EXPECT_EQ(path.passthrough[1].text, "M201 X1000 Y1000");
  EXPECT_EQ(path.passthrough[1].before_move, 1u);
  EXPECT_EQ(path.passthrough[2].text, "SET_VELOCITY_LIMIT ACCEL=500");
  EXPECT_EQ(path.passthrough[3].text, "T1");
  EXPECT_EQ(path.passthrough[4].text, "M117 Layer 1 ok");
  EXPECT_EQ(path.passthrough[4].line, 6);
}

TEST(GcodeReader, PolylineIsRapidThenFeedMoves) {
  const Toolpath path = toolpath_from_polyline({{1, 0, 0, 0}, {2, 0, 0, 0}, {2, 1, 0, 0}}, 10);
  ASSERT_EQ(path.moves.size(), 3u);
  EXPECT_EQ(path.moves[0].kind, MoveKind::kRapid);
  EXPECT_EQ(path.moves[2].kind, MoveKind::kLinear);
  EXPECT_DOUBLE_EQ(path.moves[2].feed_mm_s, 10);
  GcodeReadOptions narrow;
  narrow.travel[1] = AxisTravel{0, 0.5};
  try {
    toolpath_from_polyline({{1, 0, 0, 0}, {2, 1, 0, 0}}, 10, narrow);
    FAIL();
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "points[1][1]");
  }
  EXPECT_THROW(toolpath_from_polyline({{1, 0, 0, 0}, {2, 1, 0, 0}}, 0), InvalidInput);
}

struct BadCase {
  const char* program;
  int line;
  const char* word;
  const char* problem;  ///< a part of the message
};

TEST(GcodeReader, RefusesBadProgramsWithLineAndWord) {
  GcodeReadOptions machine;
  machine.travel[0] = AxisTravel{0, 100};
  machine.travel[1] = AxisTravel{-20, 5};
  machine.axis_present[3] = false;  // no extruder
  const BadCase cases[] = {
      {"G0 X1\nG5 X2\n", 2, "G5", "unknown G word"},
      {"G0 X1\nG38.2 Z-5\n", 2, "G38.2", "unknown G word"},
      // Radius to the start 10, to the end 9 (centre (0, 9)): 1 mm off, allowed 0.002 mm.
      {"G0 X0 Y0\nG0 X0 Y-1\nG2 X10 Y-1 I0 J-9 F60\n", 3, "G2", "differs from the radius"},
      {"G0 X1\nG1 X10\n", 2, "G1", "without a feed rate"},
      {"G0 X1\nG0 X150\n", 2, "X150", "past its travel"},
      // A half turn about (10, 0) of radius 10, counter-clockwise: its top is at y = 10 > 5.
      {"G0 X20 Y0\nG3 X0 Y0 I-10 J0 F60\n", 2, "G3", "past its travel"},
      {"G0 X1\nG1 A5 F60\n", 2, "A5", "not supported"},
      {"G0 X1..2\n", 1, "X1..2", "expected a number"},
      {"G0 X1\nG2 X1 Y0 R10 F60\n", 2, "R10", "full circle"},
      {"G0 X10\nG2 X50 Y0 R5 F60\n", 2, "R5", "less than half"},
      {"G1 X1 F60 (open comment\n", 1, "(", "closing"},
      {"G0 X1\nG1 X2 E1 F60\n", 2, "E1", "no axis e"},
      {"G0 X1\nG2 X2 Y0 F60\n", 2, "G2", "centre (I J K) or radius"},
      {"G1 X1 F0\n", 1, "F0", "> 0"},
      {"G0 X1\nG1 X2 I1 F60\n", 2, "I1", "only used with G2/G3"},
  };
  for (const BadCase& c : cases) {
    const GcodeError e = refusal(c.program, machine);
    EXPECT_EQ(e.line(), c.line) << c.program << e.what();
    EXPECT_EQ(e.word(), c.word) << c.program << e.what();
    EXPECT_NE(std::string(e.what()).find(c.problem), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line " + std::to_string(c.line) + ", word '" + c.word),
              std::string::npos)
        << e.what();
  }
  // Within the tolerance (1 um off on radius 10) the arc is accepted, its centre moved onto
  // the bisector so that both radii agree.
  const Toolpath fixed_path =
      read_gcode("G0 X0 Y10\nG2 X10.001 Y0 I0 J-10 F60\n");  // kept: the arc lives in it
  const ArcGeometry& fixed = *fixed_path.moves[1].arc;
  EXPECT_NEAR((fixed.at(1) - Eigen::Vector3d(10.001, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((fixed.at(0) - Eigen::Vector3d(0, 10, 0)).norm(), 0, 1e-12);
  // The error carries its field path once nested.
  EXPECT_EQ(refusal("G5\n").at("toolpath.gcode").field(), "toolpath.gcode");
}

}  // namespace
}  // namespace quell
