// Toolpath jobs over REST (issue 17): a Slic3r program in, compensated, and back out as G-code
// that re-reads to the compensated command within the chord tolerance.
#include <cmath>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "json_schema.hpp"
#include "quell/toolpath.hpp"
#include "server_process.hpp"
#include "toolpath_timing.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

json disc_job() {
  return {{"toolpath", {{"gcode", read_text(kSharedTestData / "slicer" / "disc.gcode")}}},
          {"machine",
           json::parse(read_text(kSharedTestData / "toolpath" / "seed_printer_machine.json"))}};
}

json schema(const char* name) {
  return json::parse(read_text(kSchemaDir / name));
}

/// Where the G-code's moves are at time t: each move from its start to its end at constant
/// speed, taking length / F (G1; E-only moves by |delta E|) or its dwell.
struct Timeline {
  std::vector<double> t;              ///< move end times, s
  std::vector<ToolpathPoint> points;  ///< positions at those times
  ToolpathPoint at(double time) const {
    const auto after = std::lower_bound(t.begin(), t.end(), time);
    if (after == t.begin()) return points.front();
    if (after == t.end()) return points.back();
    const std::size_t j = static_cast<std::size_t>(after - t.begin());
    const double f = (time - t[j - 1]) / (t[j] - t[j - 1]);
    ToolpathPoint p;
    for (int a = 0; a < kToolpathAxes; ++a)
      p[a] = points[j - 1][a] + f * (points[j][a] - points[j - 1][a]);
    return p;
  }
};

Timeline timeline(const Toolpath& path) {
  Timeline line;
  line.t.push_back(0);
  line.points.push_back(path.moves.front().end);  // the G0 to the first sample
  for (std::size_t i = 1; i < path.moves.size(); ++i) {
    line.t.push_back(line.t.back() + testing::move_duration(path.moves[i]));
    line.points.push_back(path.moves[i].end);
  }
  return line;
}

class ToolpathApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
};

TEST_F(ToolpathApiTest, SlicerProgramInCompensatedGcodeOut) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const json job = disc_job();
  EXPECT_THAT(validate_schema(schema("job.schema.json"), job,
                              {{"plant.schema.json", schema("plant.schema.json")}}),
              IsEmpty());
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = json::parse(accepted.body)["id"];
  ASSERT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  const json result = json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
  EXPECT_THAT(validate_schema(schema("result.schema.json"), result), IsEmpty());
  ASSERT_TRUE(result.contains("toolpath"));
  const json& toolpath = result["toolpath"];
  EXPECT_EQ(toolpath["source"], "gcode");
  ASSERT_EQ(toolpath["axes"].size(), 4u);
  ASSERT_EQ(result["axes"].size(), 2u);  // x and y have plants; z and e are carried
  const double ts = result["sample_time_s"];
  const std::size_t samples = result["axes"][0]["command"].size();
  // The plan plus the default settle hold of a toolpath job, 0.3 s.
  EXPECT_EQ(samples, toolpath["samples"].get<std::size_t>() + 300);
  // FBS on the seed plants: the planned path is tracked far better than uncompensated.
  for (const json& axis : result["axes"]) {
    EXPECT_LT(axis["metrics"]["rms_error"].get<double>(),
              0.1 * axis["metrics"]["uncompensated_rms_error"].get<double>());
  }

  const double tolerance = 0.002;
  const auto gcode = server.get("/api/v1/jobs/" + id + "/result.gcode?chord_tolerance_mm=0.002");
  ASSERT_EQ(gcode.status, 200) << gcode.body;
  EXPECT_THAT(gcode.header("content-type").value_or(""), HasSubstr("text/x-gcode"));
  EXPECT_THAT(gcode.body, HasSubstr("job " + id));
  EXPECT_THAT(gcode.body, HasSubstr("ASSUMES the machine's planner"));
  EXPECT_THAT(gcode.body, HasSubstr("M109 S200"));

  // Re-read with the reader and replay at constant speed per move: every sample of the
  // command (x, y) and of the carried axes (z, e) within the tolerance at its own time; the
  // moves end on whole samples and the last at the command's end.
  const Toolpath again = read_gcode(gcode.body);
  const Timeline replay = timeline(again);
  for (const double t : replay.t) {
    ASSERT_NEAR(t / ts, std::round(t / ts), 1e-3) << t;
  }
  EXPECT_NEAR(replay.t.back(), static_cast<double>(samples - 1) * ts, 1e-6);
  std::array<const json*, kToolpathAxes> series{};
  for (const json& axis : toolpath["axes"]) {
    const int a = axis["name"] == "x" ? 0 : axis["name"] == "y" ? 1 : axis["name"] == "z" ? 2 : 3;
    series[a] = &axis["planned"];
    for (const json& compensated : result["axes"])
      if (compensated["name"] == axis["name"]) series[a] = &compensated["command"];
  }
  // A carried axis is planned without the settle hold: it holds its last value.
  const auto value = [&](int a, std::size_t k) {
    return (*series[a])[std::min(k, series[a]->size() - 1)].get<double>();
  };
  double worst_xyz = 0, worst_e = 0;
  for (std::size_t k = 0; k < samples; ++k) {
    const ToolpathPoint p = replay.at(static_cast<double>(k) * ts);
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += std::pow(p[a] - value(a, k), 2);
    worst_xyz = std::max(worst_xyz, std::sqrt(d2));
    worst_e = std::max(worst_e, std::abs(p[3] - value(3, k)));
  }
  // The tolerance plus the printed precision (6 decimals, and F to 7 significant digits).
  EXPECT_LE(worst_xyz, tolerance + 1e-5);
  EXPECT_LE(worst_e, tolerance + 1e-5);
  EXPECT_GT(again.moves.size(), 100u);
  EXPECT_LT(again.moves.size(), samples / 2);  // decimated, not one move per sample
}

TEST_F(ToolpathApiTest, BadProgramsAreRefusedWithLineAndWord) {
  ServerProcess server(dir_.path() / "data", {"--max-samples", "1000"});
  ASSERT_TRUE(server.started()) << server.banner();
  struct Case {
    std::string gcode;
    int line;
    std::string word;
  };
  for (const Case& c : std::vector<Case>{{"G1 X1 F60\nG5 X2\n", 2, "G5"},
                                         {"G0 X10\nG0 X500\n", 2, "X500"},
                                         {"G1 X10\n", 1, "G1"},
                                         {"G0 X10 Y10\nG2 X20 Y12 I5 J0 F600\n", 2, "G2"}}) {
    json job = disc_job();
    job["toolpath"]["gcode"] = c.gcode;
    const auto refused = server.post("/api/v1/jobs", job.dump());
    ASSERT_EQ(refused.status, 400) << refused.body;
    const json error = json::parse(refused.body)["error"];
    EXPECT_EQ(error["field"], "toolpath.gcode") << refused.body;
    EXPECT_EQ(error["line"], c.line) << refused.body;
    EXPECT_EQ(error["word"], c.word) << refused.body;
  }
  // The slicer disc plans 20,885 samples at 1 ms: over this server's --max-samples 1000.
  const auto too_long = server.post("/api/v1/jobs", disc_job().dump());
  ASSERT_EQ(too_long.status, 400);
  const json error = json::parse(too_long.body)["error"];
  EXPECT_EQ(error["code"], "too_many_samples");
  EXPECT_EQ(error["field"], "toolpath");
  // Machine errors name the machine field.
  json no_accel = disc_job();
  no_accel["machine"]["axes"][1].erase("acceleration");
  const auto missing = server.post("/api/v1/jobs", no_accel.dump());
  ASSERT_EQ(missing.status, 400);
  EXPECT_EQ(json::parse(missing.body)["error"]["field"], "machine.axes[1].acceleration");
  json both = disc_job();
  both["axes"] = json::array();
  EXPECT_EQ(json::parse(server.post("/api/v1/jobs", both.dump()).body)["error"]["field"], "axes");
}

TEST_F(ToolpathApiTest, PolylineJobAndGcodeOfAnOrdinaryJob) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  json job = disc_job();
  job.erase("toolpath");
  job["toolpath"]["polyline"] = {{"points", {{10, 10, 0}, {30, 10, 0}, {30, 30, 0}}}, {"feed", 50}};
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = json::parse(accepted.body)["id"];
  ASSERT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  const json result = json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
  EXPECT_EQ(result["toolpath"]["source"], "polyline");
  // Two corners: the rapid from home (0, 0) into the first line, and (30, 10).
  EXPECT_EQ(result["toolpath"]["blends"], 2);
  const auto bad_tolerance =
      server.get("/api/v1/jobs/" + id + "/result.gcode?chord_tolerance_mm=0");
  EXPECT_EQ(bad_tolerance.status, 400);
  // A job with per-axis desired has no toolpath: no G-code.
  const auto plain = server.post("/api/v1/jobs", tiny_job().dump());
  ASSERT_EQ(plain.status, 202);
  const std::string plain_id = json::parse(plain.body)["id"];
  server.wait_for_job(plain_id);
  EXPECT_EQ(server.get("/api/v1/jobs/" + plain_id + "/result.gcode").status, 409);
}

}  // namespace
}  // namespace quell::testing
