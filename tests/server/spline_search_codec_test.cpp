// C2 "spline" search fields (control_points "auto", knots "adaptive") and C3 "spline_search".
#include <string>

#include "codec_test_support.hpp"
#include "quell/codec/json_codec.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;
using testing::expect_invalid;
using testing::valid_job;

const PlantResolver kNoPlants = no_stored_plants();

json auto_job() {
  json document = valid_job();  // 201 samples
  document["spline"] = {{"degree", 5},
                        {"control_points", "auto"},
                        {"target_rms", 1e-3},
                        {"min_control_points", 8},
                        {"max_control_points", 20}};
  return document;
}

TEST(SplineSearchCodec, AutoControlPointsAreRead) {
  const CompensationJob job = job_from_json(auto_job(), kNoPlants);
  ASSERT_TRUE(job.spline.search.has_value());
  EXPECT_EQ(job.spline.search->mode, SplineSearchSpec::Mode::kControlPoints);
  EXPECT_EQ(job.spline.search->target_rms, 1e-3);
  EXPECT_EQ(job.spline.search->min_control_points, 8);
  EXPECT_EQ(job.spline.search->max_control_points, 20);
  EXPECT_FALSE(job.spline.control_points);
}

TEST(SplineSearchCodec, AdaptiveKnotsStartFromControlPoints) {
  json document = valid_job();
  document["spline"] = {{"knots", "adaptive"}, {"control_points", 10}, {"max_control_points", 15}};
  const CompensationJob job = job_from_json(document, kNoPlants);
  ASSERT_TRUE(job.spline.search.has_value());
  EXPECT_EQ(job.spline.search->mode, SplineSearchSpec::Mode::kAdaptiveKnots);
  EXPECT_EQ(job.spline.control_points, 10);
  EXPECT_TRUE(job.spline.knots.empty());
}

TEST(SplineSearchCodec, RefusalsNameTheField) {
  json document = auto_job();
  document["spline"]["control_points"] = "many";
  expect_invalid([&] { read_job(document, kNoPlants); }, "spline.control_points",
                 "the only word allowed is \"auto\"");
  document = valid_job();
  document["spline"]["target_rms"] = 1e-3;
  expect_invalid([&] { read_job(document, kNoPlants); }, "spline.target_rms",
                 "only with control_points \"auto\" or knots \"adaptive\"");
  document = auto_job();
  document["spline"]["target_rms"] = -1;
  expect_invalid([&] { read_job(document, kNoPlants); }, "spline.target_rms", "> 0");
  document = auto_job();
  document["spline"]["knots"] = "adaptive";
  expect_invalid([&] { read_job(document, kNoPlants); }, "spline", "not both");
  document = auto_job();
  document["spline"]["max_control_points"] = 1000;  // 201 samples, and over the candidate cap
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "spline.max_control_points",
                 "candidates");
  document = auto_job();
  document["lookahead"] = {{"mode", "limited"}, {"window_samples", 100}, {"commit_samples", 40}};
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "lookahead.mode",
                 "needs full look-ahead");
}

TEST(SplineSearchCodec, ResultReportsTheChoiceAndTrajectory) {
  const CompensationResult result = compensate(job_from_json(auto_job(), kNoPlants));
  ASSERT_TRUE(result.succeeded()) << result.solver.message;
  const json out = result_to_json(result, "job-1");
  ASSERT_TRUE(out.contains("spline_search"));
  const json& s = out["spline_search"];
  EXPECT_EQ(s["mode"], "control_points");
  EXPECT_EQ(s["metric"], "worst_axis_rms_error");
  EXPECT_EQ(s["target_rms"], 1e-3);
  EXPECT_EQ(s["control_points"], result.spline_search->chosen_control_points);
  EXPECT_EQ(s["knots"].size(), result.spline_search->knots.size());
  ASSERT_EQ(s["trajectory"].size(), result.spline_search->trajectory.size());
  EXPECT_EQ(s["trajectory"][0]["control_points"], 8);
  EXPECT_EQ(s["trajectory"][0]["status"], "optimal");
  EXPECT_FALSE(s["trajectory"][0].contains("inserted_knots"));
  // The direct text writer gives the same object.
  EXPECT_EQ(json::parse(result_to_json_text(result, "job-1"))["spline_search"], s);
  // A job without a search has no such member.
  EXPECT_FALSE(result_to_json(compensate(job_from_json(valid_job(), kNoPlants)), "j")
                   .contains("spline_search"));
}

}  // namespace
}  // namespace quell::codec
