// C2 job JSON: the field mapping, the defaults of C2, and one test per validation rule.
#include <string>
#include <variant>
#include <vector>

#include "codec_test_support.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/limits.hpp"
#include "quell/codec/stream_codec.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;
using testing::axis;
using testing::expect_invalid;
using testing::modal_model;
using testing::valid_job;

const PlantResolver kNoPlants = no_stored_plants();

// Codec rules only (read_job); a few tests below also run core's validation (job_from_json).
void expect_job_invalid(const json& job, const std::string& field, const std::string& problem) {
  expect_invalid([&] { read_job(job, kNoPlants); }, field, problem);
}

TEST(JobCodec, ValidJobMapsEveryField) {
  const CompensationJob job = job_from_json(valid_job(), kNoPlants);
  EXPECT_EQ(job.sample_time_s, 0.001);
  ASSERT_EQ(job.axes.size(), 1u);
  EXPECT_EQ(job.axes[0].name, "x");
  ASSERT_EQ(job.axes[0].desired.size(), 201);
  EXPECT_EQ(job.axes[0].desired[200], 1.0);
  EXPECT_TRUE(std::holds_alternative<ModalModel>(job.axes[0].plant));
  EXPECT_EQ(job.spline.degree, 5);
  EXPECT_EQ(job.spline.control_points, 10);
}

TEST(JobCodec, DefaultsAreThoseOfC2) {
  json document = valid_job();
  document.erase("spline");
  const CompensationJob job = read_job(document, kNoPlants);
  EXPECT_EQ(job.spline.degree, 5);
  EXPECT_FALSE(job.spline.control_points);  // core: one control point per 200 samples
  EXPECT_FALSE(job.spline.knot_spacing_samples);
  EXPECT_TRUE(job.spline.knots.empty());
  EXPECT_FALSE(job.limits.any());
  EXPECT_EQ(job.initial_derivatives, 2);
  EXPECT_EQ(job.tracking_weights, (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(job.settle_s, 0.0);
  EXPECT_EQ(job.lookahead.mode, LookaheadMode::kFull);
}

TEST(JobCodec, EveryOptionalSectionIsRead) {
  json document = valid_job();
  document["limits"] = {{"command", {{"velocity", 100}, {"acceleration", 8000}, {"jerk", nullptr}}},
                        {"output", {{"jerk", 1e6}}}};
  document["initial_conditions"] = {{"derivatives", -1}};
  document["tracking_weights"] = {{"velocity", 0.01}, {"acceleration", 0.0}};
  document["settle_s"] = 0.05;
  document["lookahead"] = {{"mode", "limited"}, {"window_samples", 100}, {"commit_samples", 40}};
  const CompensationJob job = read_job(document, kNoPlants);
  EXPECT_EQ(job.limits.command.by_order[0], 100.0);
  EXPECT_EQ(job.limits.command.by_order[1], 8000.0);
  EXPECT_FALSE(job.limits.command.by_order[2]);
  EXPECT_FALSE(job.limits.output.by_order[0]);
  EXPECT_EQ(job.limits.output.by_order[2], 1e6);
  EXPECT_EQ(job.initial_derivatives, -1);
  EXPECT_EQ(job.tracking_weights, (std::array<double, 3>{0.01, 0, 0}));
  EXPECT_EQ(job.settle_s, 0.05);
  EXPECT_EQ(job.lookahead.mode, LookaheadMode::kLimited);
  EXPECT_EQ(job.lookahead.window_samples, 100);
  EXPECT_EQ(job.lookahead.commit_samples, 40);
}

TEST(JobCodec, NullMeansNotGiven) {
  json document = valid_job();
  document["limits"] = nullptr;
  document["settle_s"] = nullptr;
  document["limits"] = {{"command", nullptr}, {"output", {{"velocity", nullptr}}}};
  const CompensationJob job = read_job(document, kNoPlants);
  EXPECT_FALSE(job.limits.any());
  EXPECT_EQ(job.settle_s, 0.0);
}

TEST(JobCodec, SeedJobWithAllNullLimitsPassesCoreValidation) {
  json document = valid_job();
  document["limits"] = {{"command", {{"velocity", nullptr}}}, {"output", nullptr}};
  document["initial_conditions"] = {{"derivatives", 2}};
  document["lookahead"] = {{"mode", "full"}};
  EXPECT_NO_THROW(job_from_json(document, kNoPlants));
}

// --- top level -----------------------------------------------------------------------------

TEST(JobCodec, JobMustBeAnObject) {
  expect_job_invalid(json::array(), "", "expected an object, got array");
}

TEST(JobCodec, UnknownTopLevelKeyIsRefusedWithASuggestion) {
  json document = valid_job();
  document["setle_s"] = 0.1;
  expect_job_invalid(document, "setle_s", "unknown field (did you mean 'settle_s'?)");
}

TEST(JobCodec, UnknownKeyFarFromAnyIsRefused) {
  json document = valid_job();
  document["priority"] = 3;
  expect_job_invalid(document, "priority", "unknown field; allowed fields: sample_time_s, axes");
}

TEST(JobCodec, UnknownNestedKeyIsRefused) {
  json document = valid_job();
  document["spline"]["degre"] = 5;
  expect_job_invalid(document, "spline.degre", "did you mean 'degree'?");
}

TEST(JobCodec, SampleTimeIsRequired) {
  json document = valid_job();
  document.erase("sample_time_s");
  expect_job_invalid(document, "sample_time_s", "missing required field");
}

TEST(JobCodec, SampleTimeMustBePositive) {
  json document = valid_job();
  document["sample_time_s"] = -0.001;
  expect_job_invalid(document, "sample_time_s", "must be > 0, got -0.001");
}

TEST(JobCodec, SampleTimeMustBeANumber) {
  json document = valid_job();
  document["sample_time_s"] = "0.001";
  expect_job_invalid(document, "sample_time_s", "expected a number, got string");
}

TEST(JobCodec, RequiredFieldMustNotBeNull) {
  json document = valid_job();
  document["sample_time_s"] = nullptr;
  expect_job_invalid(document, "sample_time_s", "required field is null");
}

// --- axes ----------------------------------------------------------------------------------

TEST(JobCodec, AxesAreRequired) {
  json document = valid_job();
  document.erase("axes");
  expect_job_invalid(document, "axes", "missing required field");
}

TEST(JobCodec, AxesMustNotBeEmpty) {
  json document = valid_job();
  document["axes"] = json::array();
  expect_job_invalid(document, "axes", "must not be empty");
}

TEST(JobCodec, AtMostSixteenAxes) {
  json document = valid_job();
  document["axes"] = json::array();
  for (std::size_t i = 0; i <= kMaxAxes; ++i) {
    document["axes"].push_back(axis(std::string(1, static_cast<char>('a' + i))));
  }
  expect_job_invalid(document, "axes", "has 17 entries, more than the maximum 16");
}

TEST(JobCodec, AxisMustBeAnObject) {
  json document = valid_job();
  document["axes"].push_back("y");
  expect_job_invalid(document, "axes[1]", "expected an object, got string");
}

TEST(JobCodec, AxisNameIsRequired) {
  json document = valid_job();
  document["axes"][0].erase("name");
  expect_job_invalid(document, "axes[0].name", "missing required field");
}

TEST(JobCodec, AxisNameMustNotBeEmpty) {
  json document = valid_job();
  document["axes"][0]["name"] = "";
  expect_job_invalid(document, "axes[0].name", "must not be empty");
}

TEST(JobCodec, AxisNamesMustBeUnique) {
  json document = valid_job();
  document["axes"].push_back(axis("x"));
  expect_job_invalid(document, "axes[1].name", "duplicate axis name 'x' (also axes[0].name)");
}

TEST(JobCodec, DesiredWithAStringNamesTheIndex) {
  json document = valid_job();
  document["axes"][0]["desired"][17] = "0.5";
  expect_job_invalid(document, "axes[0].desired[17]", "expected a number, got string");
}

TEST(JobCodec, DesiredMustBeAnArray) {
  json document = valid_job();
  document["axes"][0]["desired"] = 1.0;
  expect_job_invalid(document, "axes[0].desired", "expected an array, got number");
}

TEST(JobCodec, DesiredMustNotBeEmpty) {
  json document = valid_job();
  document["axes"][0]["desired"] = json::array();
  expect_job_invalid(document, "axes[0].desired", "must not be empty");
}

TEST(JobCodec, DesiredMustBeFinite) {
  json document = valid_job();
  document["axes"][0]["desired"][3] = std::numeric_limits<double>::infinity();
  expect_job_invalid(document, "axes[0].desired[3]", "must be a finite number");
}

TEST(JobCodec, AxisNeedsAPlant) {
  json document = valid_job();
  document["axes"][0].erase("plant");
  expect_job_invalid(document, "axes[0].plant", "missing required field (or give plant_id)");
}

TEST(JobCodec, AxisTakesPlantOrPlantIdNotBoth) {
  json document = valid_job();
  document["axes"][0]["plant_id"] = "stage-x";
  expect_job_invalid(document, "axes[0]", "give either plant or plant_id, not both");
}

TEST(JobCodec, UnknownPlantIdIsRefused) {
  json document = valid_job();
  json second = axis("y");
  second.erase("plant");
  second["plant_id"] = "no-such-plant";
  document["axes"].push_back(second);
  expect_job_invalid(document, "axes[1].plant_id", "unknown plant id 'no-such-plant'");
}

TEST(JobCodec, PlantIdIsResolved) {
  json document = valid_job();
  document["axes"][0].erase("plant");
  document["axes"][0]["plant_id"] = "stage-x";
  const PlantResolver store = [](const std::string& id) -> std::optional<PlantModel> {
    if (id != "stage-x") return std::nullopt;
    return plant_model_from_json(modal_model());
  };
  const CompensationJob job = job_from_json(document, store);
  EXPECT_TRUE(std::holds_alternative<ModalModel>(job.axes[0].plant));
}

TEST(JobCodec, PlantIdMustBeAString) {
  json document = valid_job();
  document["axes"][0].erase("plant");
  document["axes"][0]["plant_id"] = 7;
  expect_job_invalid(document, "axes[0].plant_id", "expected a string, got number");
}

TEST(JobCodec, PlantErrorsCarryTheFullPath) {
  json document = valid_job();
  document["axes"][0]["plant"]["model"]["modes"][0]["frequency_hz"] = "20";
  expect_job_invalid(document, "axes[0].plant.model.modes[0].frequency_hz",
                     "expected a number, got string");
}

TEST(JobCodec, CorePlantValidationIsPrefixed) {
  json document = valid_job();
  document["axes"][0]["plant"]["model"]["modes"][0]["damping_ratio"] = -0.2;
  expect_job_invalid(document, "axes[0].plant.model.modes[0].damping_ratio", "");
}

TEST(JobCodec, PlantNameIsOptionalButMustBeAString) {
  json document = valid_job();
  document["axes"][0]["plant"]["name"] = 5;
  expect_job_invalid(document, "axes[0].plant.name", "expected a string, got number");
}

TEST(JobCodec, FrfPlantErrorsKeepTheirC2Path) {
  json document = valid_job();
  document["axes"][0]["plant"]["model"] = {{"type", "frf"}};
  expect_job_invalid(document, "axes[0].plant.model.frequency_hz", "missing required field");
}

TEST(JobCodec, CoreValidationErrorsKeepTheirC2Path) {
  // Axes of different lengths: a rule of core's quell::validate(CompensationJob).
  json document = valid_job();
  json second = axis("y");
  second["desired"].erase(second["desired"].size() - 1);
  document["axes"].push_back(second);
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "axes[1].desired", "samples");
}

// --- spline --------------------------------------------------------------------------------

TEST(JobCodec, SplineDegreeMustBeAnInteger) {
  json document = valid_job();
  document["spline"]["degree"] = "5";
  expect_job_invalid(document, "spline.degree", "expected an integer, got string");
  document["spline"]["degree"] = 5.5;
  expect_job_invalid(document, "spline.degree", "expected an integer, got 5.5");
}

TEST(JobCodec, SplineDegreeAcceptsAnIntegralFloat) {
  json document = valid_job();
  document["spline"]["degree"] = 3.0;
  EXPECT_EQ(read_job(document, kNoPlants).spline.degree, 3);
}

TEST(JobCodec, SplineDegreeRange) {
  json document = valid_job();
  document["spline"]["degree"] = 12;
  expect_job_invalid(document, "spline.degree", "must be an integer from 1 to 9, got 12");
  document["spline"]["degree"] = 0;
  expect_job_invalid(document, "spline.degree", "must be an integer from 1 to 9, got 0");
}

TEST(JobCodec, SplineTakesOneKnotChoice) {
  json document = valid_job();
  document["spline"]["knot_spacing_samples"] = 20;
  expect_job_invalid(document, "spline",
                     "give at most one of control_points, knot_spacing_samples and knots");
}

TEST(JobCodec, ControlPointsAreLimited) {
  json document = valid_job();
  document["spline"]["control_points"] = 200000;
  expect_job_invalid(document, "spline.control_points",
                     "must be an integer from 2 to 100000, got 200000");
}

TEST(JobCodec, HugeIntegerIsOutOfRangeNotWrapped) {
  json document = valid_job();
  document["spline"]["control_points"] = 18446744073709551615ull;
  expect_job_invalid(document, "spline.control_points", "got 18446744073709551615");
  document["spline"]["control_points"] = 1e300;
  expect_job_invalid(document, "spline.control_points", "must be an integer from 2 to 100000");
}

TEST(JobCodec, KnotSpacingMustBePositive) {
  json document = valid_job();
  document["spline"].erase("control_points");
  document["spline"]["knot_spacing_samples"] = 0;
  expect_job_invalid(document, "spline.knot_spacing_samples", "must be > 0");
}

TEST(JobCodec, KnotSpacingMayNotImplyTooManyControlPoints) {
  json document = valid_job();
  document["spline"].erase("control_points");
  document["spline"]["knot_spacing_samples"] = 0.001;
  expect_job_invalid(document, "spline.knot_spacing_samples",
                     "more than the maximum 100000 control points");
}

TEST(JobCodec, ExplicitKnotsAndWeightsAreRead) {
  json document = valid_job();
  document["spline"] = {
      {"degree", 1}, {"knots", {0.0, 0.0, 0.5, 1.0, 1.0}}, {"weights", {1.0, 2.0, 1.0}}};
  const CompensationJob job = read_job(document, kNoPlants);
  EXPECT_EQ(job.spline.degree, 1);
  EXPECT_EQ(job.spline.knots, (std::vector<double>{0.0, 0.0, 0.5, 1.0, 1.0}));
  EXPECT_EQ(job.spline.weights, (std::vector<double>{1.0, 2.0, 1.0}));
}

TEST(JobCodec, KnotMustBeANumber) {
  json document = valid_job();
  document["spline"] = {{"knots", {0.0, 0.0, "x", 1.0}}};
  expect_job_invalid(document, "spline.knots[2]", "expected a number, got string");
}

TEST(JobCodec, WeightsMustBePositive) {
  json document = valid_job();
  document["spline"]["weights"] = json::array({1.0, -1.0});
  expect_job_invalid(document, "spline.weights[1]", "must be > 0, got -1.0");
}

TEST(JobCodec, CoreSplineRulesArePrefixed) {
  // Fewer control points than degree + 1: core's make_spline rule, seen as "spline.*".
  json document = valid_job();
  document["spline"]["control_points"] = 3;
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "spline.control_points", "");
}

// --- limits, initial conditions, weights, settle, look-ahead --------------------------------

TEST(JobCodec, LimitsMustBeAnObject) {
  json document = valid_job();
  document["limits"] = 100;
  expect_job_invalid(document, "limits", "expected an object, got number");
}

TEST(JobCodec, LimitSectionKeysAreChecked) {
  json document = valid_job();
  document["limits"] = {{"commands", json::object()}};
  expect_job_invalid(document, "limits.commands", "did you mean 'command'?");
}

TEST(JobCodec, LimitMustBePositive) {
  json document = valid_job();
  document["limits"] = {{"command", {{"velocity", -100}}}};
  expect_job_invalid(document, "limits.command.velocity", "must be > 0, got -100");
}

TEST(JobCodec, TravelLimitsForEveryAxisOrPerAxis) {
  json document = valid_job();
  document["limits"] = {{"command", {{"position", {{"min", -5}, {"max", 5.5}}}}},
                        {"output", {{"position", json::array({{{"max", 2}}})}}}};
  const CompensationJob job = job_from_json(document, kNoPlants);
  ASSERT_EQ(job.limits.command.position.size(), 1u);
  EXPECT_EQ(job.limits.command.position[0].min, -5.0);
  EXPECT_EQ(job.limits.command.position[0].max, 5.5);
  ASSERT_EQ(job.limits.output.position.size(), 1u);
  EXPECT_FALSE(job.limits.output.position[0].min);
  EXPECT_EQ(job.limits.output.position[0].max, 2.0);
}

TEST(JobCodec, TravelLimitKeysAndOrderAreChecked) {
  json document = valid_job();
  document["limits"] = {{"command", {{"position", {{"maximum", 5}}}}}};
  expect_job_invalid(document, "limits.command.position.maximum", "allowed fields: min, max");
  document["limits"] = {{"command", {{"position", {{"min", 5}, {"max", 1}}}}}};
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "limits.command.position",
                 "must be below max");
  document["limits"] = {{"output", {{"position", json::array({{{"max", 1}}, {{"max", 2}}})}}}};
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "limits.output.position",
                 "one for every axis or one per axis (1)");
}

TEST(JobCodec, StreamRefusesTravelLimits) {
  const json options = {{"limits", {{"output", {{"position", {{"max", 1}}}}}}}};
  expect_invalid([&] { stream_settings_from_json(options, 0.001, "options_json"); },
                 "options_json.limits.output.position", "need full look-ahead");
}

TEST(JobCodec, ObjectiveNormIsReadAndChecked) {
  json document = valid_job();
  EXPECT_EQ(job_from_json(document, kNoPlants).objective.norm, ErrorNorm::kTwo);
  document["objective"] = {{"norm", "inf"}};
  EXPECT_EQ(job_from_json(document, kNoPlants).objective.norm, ErrorNorm::kInf);
  document["objective"] = {{"norm", 2}, {"max_error_weight", 0.5}};
  const CompensationJob mix = job_from_json(document, kNoPlants);
  EXPECT_EQ(mix.objective.norm, ErrorNorm::kTwo);
  EXPECT_EQ(mix.objective.max_error_weight, 0.5);
  document["objective"] = {{"norm", 1}};
  expect_job_invalid(document, "objective.norm", "unknown norm 1 (allowed: 2, \"inf\")");
  document["objective"] = {{"norm", "inf"}, {"max_error_weight", 1}};
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "objective.max_error_weight",
                 "applies to norm 2 only");
  document["objective"] = {{"norm", "inf"}};
  document["lookahead"] = {{"mode", "limited"}, {"window_samples", 100}, {"commit_samples", 20}};
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "objective.norm",
                 "needs full look-ahead");
}

TEST(JobCodec, LimitMustBeANumberOrNull) {
  json document = valid_job();
  document["limits"] = {{"output", {{"acceleration", "8000"}}}};
  expect_job_invalid(document, "limits.output.acceleration", "expected a number, got string");
}

TEST(JobCodec, InitialConditionsDerivativesRange) {
  json document = valid_job();
  document["initial_conditions"] = {{"derivatives", -2}};
  expect_job_invalid(document, "initial_conditions.derivatives", "from -1 to 8, got -2");
}

TEST(JobCodec, InitialConditionsWithoutDerivativesKeepTheDefault) {
  json document = valid_job();
  document["initial_conditions"] = json::object();
  EXPECT_EQ(read_job(document, kNoPlants).initial_derivatives, 2);
}

TEST(JobCodec, TrackingWeightMustNotBeNegative) {
  json document = valid_job();
  document["tracking_weights"] = {{"jerk", -1e-9}};
  expect_job_invalid(document, "tracking_weights.jerk", "must be >= 0");
}

TEST(JobCodec, SettleTimeMustNotBeNegative) {
  json document = valid_job();
  document["settle_s"] = -0.1;
  expect_job_invalid(document, "settle_s", "must be >= 0, got -0.1");
}

TEST(JobCodec, SettleHoldMayNotExceedTheSampleLimit) {
  json document = valid_job();
  document["settle_s"] = 1e4;  // 1e7 samples at 1 ms, plus the 201 of the move
  expect_job_invalid(document, "settle_s", "more than the maximum 10000000 samples per axis");
}

TEST(JobCodec, LookaheadModeIsRequired) {
  json document = valid_job();
  document["lookahead"] = json::object();
  expect_job_invalid(document, "lookahead.mode", "missing required field");
}

TEST(JobCodec, UnknownLookaheadModeListsTheAllowedOnes) {
  json document = valid_job();
  document["lookahead"] = {{"mode", "partial"}};
  expect_job_invalid(document, "lookahead.mode",
                     "unknown lookahead mode 'partial' (allowed: 'full', 'limited')");
}

TEST(JobCodec, LimitedLookaheadNeedsItsWindow) {
  json document = valid_job();
  document["lookahead"] = {{"mode", "limited"}, {"commit_samples", 10}};
  expect_job_invalid(document, "lookahead.window_samples", "missing required field");
}

TEST(JobCodec, CommitMayNotExceedWindow) {
  json document = valid_job();
  document["lookahead"] = {{"mode", "limited"}, {"window_samples", 50}, {"commit_samples", 60}};
  expect_job_invalid(document, "lookahead.commit_samples", "from 1 to 50, got 60");
}

TEST(JobCodec, FullLookaheadTakesNoWindow) {
  json document = valid_job();
  document["lookahead"] = {{"mode", "full"}, {"window_samples", 50}};
  expect_job_invalid(document, "lookahead.window_samples", "only used with mode 'limited'");
}

TEST(JobCodec, CompareListsBaselinesInOrder) {
  json document = valid_job();
  EXPECT_TRUE(job_from_json(document, kNoPlants).compare.empty());
  document["compare"] = {"zpetc", "zv", "3hei"};
  EXPECT_EQ(job_from_json(document, kNoPlants).compare,
            (std::vector<std::string>{"zpetc", "zv", "3hei"}));
  document["compare"] = json::array();
  EXPECT_TRUE(job_from_json(document, kNoPlants).compare.empty());
}

TEST(JobCodec, CompareRefusesUnknownNamesAndNonStrings) {
  json document = valid_job();
  document["compare"] = {"zv", "mzv", "zvdd"};
  expect_invalid([&] { job_from_json(document, kNoPlants); }, "compare[2]",
                 "unknown baseline 'zvdd'; allowed: zv, mzv, zvd, ei, 2hei, 3hei, zpetc");
  document["compare"] = {"zv", 3};
  expect_job_invalid(document, "compare[1]", "expected a string, got number");
  document["compare"] = "zv";
  expect_job_invalid(document, "compare", "expected an array");
}

}  // namespace
}  // namespace quell::codec
