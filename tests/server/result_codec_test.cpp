// C3 result JSON: exactly the contract's field names, plus the documented extensions.
#include <cmath>
#include <set>
#include <string>

#include "codec_test_support.hpp"
#include "quell/codec/json_codec.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;
std::set<std::string> keys_of(const json& object) {
  std::set<std::string> keys;
  for (const auto& [key, value] : object.items()) keys.insert(key);
  return keys;
}

AxisResult axis_result(const std::string& name) {
  AxisResult axis;
  axis.name = name;
  axis.desired = Eigen::VectorXd::LinSpaced(5, 0.0, 1.0);
  axis.command = Eigen::Vector<double, 5>(0.0, 0.1, 1.0 / 3.0, 1e-300, 123456.789e10);
  axis.predicted_output = Eigen::VectorXd::LinSpaced(5, 0.0, 0.99);
  axis.uncompensated_output = Eigen::VectorXd::LinSpaced(5, 0.0, 0.9);
  axis.control_points = Eigen::Vector3d(0.0, 0.5, 1.0);
  axis.non_minimum_phase_zeros = {{210.5, 0.0}, {30.0, -4.0}};
  axis.metrics = {.rms_error = 1e-6,
                  .max_error = 3e-6,
                  .uncompensated_rms_error = 1e-3,
                  .uncompensated_max_error = 4e-3,
                  .command_peak = {.velocity = 1, .acceleration = 2, .jerk = 3},
                  .uncompensated_command_peak = {.velocity = 4, .acceleration = 5, .jerk = 6}};
  return axis;
}

CompensationResult two_axis_result() {
  CompensationResult result;
  result.sample_time_s = 1e-4;
  result.axes = {axis_result("x"), axis_result("y")};
  result.contour = ContourMetrics{.rms_error = 1e-6,
                                  .max_error = 2e-6,
                                  .uncompensated_rms_error = 1e-3,
                                  .uncompensated_max_error = 2e-3};
  result.solver.iterations = 1;
  result.solver.solve_ms = 12.5;
  result.solver.condition_estimate = 1e-9;
  return result;
}

TEST(ResultCodec, TopLevelFieldsAreThoseOfC3) {
  const json out = result_to_json(two_axis_result(), "job-1");
  EXPECT_EQ(keys_of(out), (std::set<std::string>{"job_id", "status", "sample_time_s", "axes",
                                                 "contour", "solver"}));
  EXPECT_EQ(out["job_id"], "job-1");
  EXPECT_EQ(out["status"], "succeeded");
  EXPECT_EQ(out["sample_time_s"], 1e-4);
  ASSERT_EQ(out["axes"].size(), 2u);
}

TEST(ResultCodec, AxisFieldsAreThoseOfC3PlusExtensions) {
  const json axis = result_to_json(two_axis_result(), "job-1")["axes"][1];
  EXPECT_EQ(keys_of(axis),
            (std::set<std::string>{"name", "command", "predicted_output", "control_points",
                                   "metrics", "non_minimum_phase_zeros"}));
  EXPECT_EQ(axis["name"], "y");
  EXPECT_EQ(axis["command"].size(), 5u);
  EXPECT_EQ(axis["predicted_output"].size(), 5u);
  EXPECT_EQ(axis["control_points"], json({0.0, 0.5, 1.0}));
  EXPECT_EQ(axis["non_minimum_phase_zeros"], json::parse("[[210.5, 0.0], [30.0, -4.0]]"));
}

TEST(ResultCodec, MetricsFieldsAreThoseOfC3PlusExtensions) {
  const json metrics = result_to_json(two_axis_result(), "job-1")["axes"][0]["metrics"];
  EXPECT_EQ(keys_of(metrics),
            (std::set<std::string>{"rms_error", "max_error", "uncompensated_rms_error",
                                   "uncompensated_max_error", "command_peak",
                                   "uncompensated_command_peak"}));
  EXPECT_EQ(metrics["rms_error"], 1e-6);
  EXPECT_EQ(metrics["uncompensated_max_error"], 4e-3);
  EXPECT_EQ(metrics["command_peak"],
            json({{"velocity", 1.0}, {"acceleration", 2.0}, {"jerk", 3.0}}));
  EXPECT_EQ(metrics["uncompensated_command_peak"]["jerk"], 6.0);
}

TEST(ResultCodec, ContourFieldsAreThoseOfC3) {
  const json contour = result_to_json(two_axis_result(), "job-1")["contour"];
  EXPECT_EQ(keys_of(contour),
            (std::set<std::string>{"rms_error", "max_error", "uncompensated_rms_error",
                                   "uncompensated_max_error"}));
  EXPECT_EQ(contour["max_error"], 2e-6);
}

TEST(ResultCodec, SolverFieldsAreThoseOfC3PlusExtensions) {
  const json solver = result_to_json(two_axis_result(), "job-1")["solver"];
  EXPECT_EQ(keys_of(solver),
            (std::set<std::string>{"status", "iterations", "solve_ms", "condition_estimate"}));
  EXPECT_EQ(solver["status"], "optimal");
  EXPECT_EQ(solver["iterations"], 1);
  EXPECT_EQ(solver["solve_ms"], 12.5);
}

TEST(ResultCodec, SingleAxisHasNoContour) {
  CompensationResult result = two_axis_result();
  result.axes.pop_back();
  result.contour.reset();
  EXPECT_FALSE(result_to_json(result, "j").contains("contour"));
}

TEST(ResultCodec, FailedJobSaysWhy) {
  CompensationResult result = two_axis_result();
  result.solver.status = SolverStatus::kInfeasible;
  result.solver.message = "command velocity limit 100 cannot be met at t = 0.25 s";
  const json out = result_to_json(result, "j");
  EXPECT_EQ(out["status"], "failed");
  EXPECT_EQ(out["solver"]["status"], "infeasible");
  EXPECT_EQ(out["solver"]["message"], result.solver.message);
  EXPECT_EQ(out["error"], json({{"code", "infeasible"}, {"message", result.solver.message}}));
}

TEST(ResultCodec, FailedJobWithoutMessageStillHasOne) {
  CompensationResult result = two_axis_result();
  result.solver.status = SolverStatus::kMaxIterations;
  EXPECT_EQ(result_to_json(result, "j")["error"]["message"], "solver status max_iterations");
}

TEST(ResultCodec, DoublesRoundTripThroughText) {
  const CompensationResult result = two_axis_result();
  const json parsed = parse_json(result_to_json(result, "j").dump());
  const json& command = parsed["axes"][0]["command"];
  ASSERT_EQ(command.size(), 5u);
  for (Eigen::Index k = 0; k < 5; ++k) {
    EXPECT_EQ(command[static_cast<std::size_t>(k)].get<double>(), result.axes[0].command[k]) << k;
  }
}

TEST(ResultCodec, DirectTextParsesToTheSameValueAsTheJsonTree) {
  CompensationResult result = two_axis_result();
  result.axes[1].command(2) = std::nan("");  // nlohmann writes null for it; so must the text
  result.axes[0].baselines = {{"zv", {.rms_error = 0.25, .max_error = 0.5, .command_peak = {}}}};
  result.solver.message = "a \"quoted\" message";
  for (const ResultJsonOptions options :
       {ResultJsonOptions{},
        ResultJsonOptions{.include_desired = true, .include_uncompensated_output = true}}) {
    const json tree = parse_json(result_to_json(result, "job \"1\"", options).dump());
    const json text = parse_json(result_to_json_text(result, "job \"1\"", options));
    EXPECT_EQ(text, tree);  // exact: every double read back bit for bit
    EXPECT_TRUE(text["axes"][1]["command"][2].is_null());
  }
  CompensationResult failed;  // no axes
  failed.solver.status = SolverStatus::kInfeasible;
  EXPECT_EQ(parse_json(result_to_json_text(failed, "f")),
            parse_json(result_to_json(failed, "f").dump()));
}

TEST(ResultCodec, SeriesBeyondC3AreOptional) {
  const json plain = result_to_json(two_axis_result(), "j")["axes"][0];
  EXPECT_FALSE(plain.contains("desired"));
  EXPECT_FALSE(plain.contains("uncompensated_output"));
  const json full =
      result_to_json(two_axis_result(), "j",
                     {.include_desired = true, .include_uncompensated_output = true})["axes"][0];
  EXPECT_EQ(full["desired"].size(), 5u);
  EXPECT_EQ(full["uncompensated_output"][4], 0.9);
}

TEST(ResultCodec, BaselinesAreWrittenOnlyWhenCompared) {
  CompensationResult result = two_axis_result();
  EXPECT_FALSE(result_to_json(result, "j")["axes"][0].contains("baselines"));
  result.axes[0].baselines = {
      {"zv", {.rms_error = 0.25, .max_error = 0.5, .command_peak = {1, 2, 3}}},
      {"zpetc", {.rms_error = 0.125, .max_error = 0.375, .command_peak = {4, 5, 6}}}};
  const json out = result_to_json(result, "j");
  EXPECT_FALSE(out["axes"][1].contains("baselines"));
  const json& baselines = out["axes"][0]["baselines"];
  EXPECT_EQ(keys_of(baselines), (std::set<std::string>{"zv", "zpetc"}));
  EXPECT_EQ(keys_of(baselines["zv"]),
            (std::set<std::string>{"rms_error", "max_error", "command_peak"}));
  EXPECT_EQ(baselines["zv"]["rms_error"], 0.25);
  EXPECT_EQ(baselines["zpetc"]["max_error"], 0.375);
  EXPECT_EQ(baselines["zpetc"]["command_peak"],
            json({{"velocity", 4.0}, {"acceleration", 5.0}, {"jerk", 6.0}}));
}

}  // namespace
}  // namespace quell::codec
