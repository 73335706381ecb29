// Chosen B-spline parameters (claim 8) through the real server: the count the service chooses
// for the seed job is the smallest that meets the target, checked by brute force over the
// same server (one plain job per count); refusals name the field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "json_schema.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::IsEmpty;

double worst_axis_rms(const json& result) {
  double worst = 0;
  for (const json& axis : result["axes"])
    worst = std::max(worst, axis["metrics"]["rms_error"].get<double>());
  return worst;
}

json finished_result(const ServerProcess& server, const json& job) {
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = json::parse(accepted.body)["id"];
  EXPECT_EQ(server.wait_for_job(id)["status"], "succeeded");
  return json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
}

TEST(SplineSearchApi, SeedJobGetsTheSmallestCountThatMeetsTheTarget) {
  TempDir dir;
  ServerProcess server(dir.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const json seed = json::parse(read_text(kSharedTestData / "seed_butterfly_job.json"));
  constexpr int lo = 40, hi = 60;
  constexpr double target = 7e-4;  // the seed's own 51 points give ~6e-4 worst-axis RMS
  json searched = seed;
  searched["spline"] = {{"degree", 5},
                        {"control_points", "auto"},
                        {"target_rms", target},
                        {"min_control_points", lo},
                        {"max_control_points", hi}};
  const SchemaFiles files{
      {"plant.schema.json", json::parse(read_text(kSchemaDir / "plant.schema.json"))}};
  EXPECT_THAT(
      validate_schema(json::parse(read_text(kSchemaDir / "job.schema.json")), searched, files),
      IsEmpty());
  const json result = finished_result(server, searched);
  const auto errors =
      validate_schema(json::parse(read_text(kSchemaDir / "result.schema.json")), result, files);
  EXPECT_THAT(errors, IsEmpty());
  ASSERT_TRUE(result.contains("spline_search")) << result.dump().substr(0, 400);
  const json& s = result["spline_search"];
  // Brute force: a plain job per count, until the first that meets the target.
  int expected = 0;
  std::vector<double> brute;
  for (int n = lo; n <= hi && expected == 0; ++n) {
    json plain = seed;
    plain["spline"] = {{"degree", 5}, {"control_points", n}};
    brute.push_back(worst_axis_rms(finished_result(server, plain)));
    if (brute.back() <= target) expected = n;
  }
  ASSERT_NE(expected, 0) << "no count of [40, 60] meets the target";
  EXPECT_EQ(s["control_points"], expected);
  EXPECT_EQ(s["target_met"], true);
  ASSERT_EQ(s["trajectory"].size(), brute.size());
  for (std::size_t i = 0; i < brute.size(); ++i) {
    EXPECT_EQ(s["trajectory"][i]["control_points"], lo + static_cast<int>(i));
    EXPECT_NEAR(s["trajectory"][i]["rms_error"].get<double>(), brute[i], 1e-12 * brute[i]);
  }
  EXPECT_NEAR(worst_axis_rms(result), brute.back(), 1e-12 * brute.back());
  EXPECT_EQ(result["axes"][0]["control_points"].size(), static_cast<std::size_t>(expected));
  EXPECT_TRUE(result.contains("contour"));
}

TEST(SplineSearchApi, RefusalsNameTheField) {
  TempDir dir;
  ServerProcess server(dir.path() / "data", {"--max-job-bytes", "1048576"});  // 1 MiB
  ASSERT_TRUE(server.started()) << server.banner();
  const auto refused = [&](const json& job, int status, const std::string& field) {
    const auto response = server.post("/api/v1/jobs", job.dump());
    EXPECT_EQ(response.status, status) << response.body;
    EXPECT_EQ(json::parse(response.body)["error"]["field"], field) << response.body;
  };
  json limited = tiny_job();  // 201 samples
  limited["spline"] = {{"control_points", "auto"}, {"target_rms", 1e-3}};
  limited["lookahead"] = {{"mode", "limited"}, {"window_samples", 100}, {"commit_samples", 40}};
  refused(limited, 400, "lookahead.mode");
  json wide = tiny_job();
  wide["spline"] = {{"control_points", "auto"},
                    {"min_control_points", 6},
                    {"max_control_points", 190}};  // 185 candidates
  refused(wide, 400, "spline.max_control_points");
  // The memory budget at the widest candidate: dense H of 249 control points is 1.5 MB.
  json dense = tiny_job();
  json& desired = dense["axes"][0]["desired"];
  while (desired.size() < 300) desired.push_back(desired.back());
  dense["spline"] = {{"degree", 3},
                     {"control_points", "auto"},
                     {"min_control_points", 200},
                     {"max_control_points", 249}};
  refused(dense, 413, "spline.max_control_points");
}

}  // namespace
}  // namespace quell::testing
