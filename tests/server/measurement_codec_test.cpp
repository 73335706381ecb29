// C7 measurement readers (JSON and CSV), C2 learn_from and plant_version, C3 learning.
#include "quell/codec/measurement_codec.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "quell/codec/json_codec.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

// The field an InvalidInput names, or "(no error)".
template <class F>
std::string field_of(F&& read) {
  try {
    read();
  } catch (const InvalidInput& error) {
    return error.field();
  }
  return "(no error)";
}

json two_axes() {
  return {{"sample_time_s", 0.001},
          {"axes",
           {{{"name", "x"}, {"output", {0.0, 1.0, 2.0}}},
            {{"name", "y"},
             {"quantity", "acceleration"},
             {"output", {0.0, 0.5, 1.0}},
             {"command", {0.0, 0.0, 1.0}}}}}};
}

TEST(MeasurementCodec, ReadsJson) {
  json body = two_axes();
  body["delay_samples"] = 2;
  body["update_plants"] = false;
  body["job_id"] = "abc";
  const MeasurementInput input = measurement_from_json(body);
  EXPECT_DOUBLE_EQ(input.sample_time_s, 0.001);
  EXPECT_EQ(input.delay_samples, 2);
  EXPECT_FALSE(input.update_plants);
  EXPECT_EQ(input.job_id, "abc");
  ASSERT_EQ(input.axes.size(), 2u);
  EXPECT_EQ(input.axes[0].quantity, MeasuredQuantity::kPosition);
  EXPECT_FALSE(input.axes[0].command.has_value());
  EXPECT_EQ(input.axes[1].quantity, MeasuredQuantity::kAcceleration);
  ASSERT_TRUE(input.axes[1].command.has_value());
  EXPECT_DOUBLE_EQ((*input.axes[1].command)[2], 1.0);
  EXPECT_DOUBLE_EQ(input.axes[0].output[1], 1.0);
}

TEST(MeasurementCodec, JsonErrorsNameTheField) {
  json body = two_axes();
  body["axes"][1]["output"][1] = nullptr;
  EXPECT_EQ(field_of([&] { measurement_from_json(body); }), "axes[1].output[1]");
  body = two_axes();
  body["axes"][0]["quantity"] = "velocity";
  EXPECT_EQ(field_of([&] { measurement_from_json(body); }), "axes[0].quantity");
  body = two_axes();
  body["delay_samples"] = -3;
  EXPECT_EQ(field_of([&] { measurement_from_json(body); }), "delay_samples");
  body = two_axes();
  body["sample_time_s"] = 0;
  EXPECT_EQ(field_of([&] { measurement_from_json(body); }), "sample_time_s");
  body = two_axes();
  body["update_plants"] = "yes";
  EXPECT_EQ(field_of([&] { measurement_from_json(body); }), "update_plants");
  body = two_axes();
  body["axes"][0]["outptu"] = body["axes"][0]["output"];
  EXPECT_EQ(field_of([&] { measurement_from_json(body); }), "axes[0].outptu");
}

TEST(MeasurementCodec, CsvEqualsJson) {
  const std::string csv =
      "t, x, y.output, y.command\n"
      "0, 0, 0, 0\n"
      "0.001, 1, 0.5, 0\n"
      "\n"
      "0.002, 2, 1, 1\n";
  const MeasurementInput input =
      measurement_from_csv(csv, {{"delay_samples", "2"}, {"update_plants", "false"}});
  const MeasurementInput expected = [] {
    json body = two_axes();
    body["axes"][1].erase("quantity");
    return measurement_from_json(body);
  }();
  EXPECT_NEAR(input.sample_time_s, 0.001, 1e-15);
  EXPECT_EQ(input.delay_samples, 2);
  EXPECT_FALSE(input.update_plants);
  ASSERT_EQ(input.axes.size(), 2u);
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_EQ(input.axes[a].name, expected.axes[a].name);
    EXPECT_EQ(input.axes[a].output, expected.axes[a].output);
    EXPECT_EQ(input.axes[a].command.has_value(), expected.axes[a].command.has_value());
  }
  EXPECT_EQ(*input.axes[1].command, *expected.axes[1].command);
}

TEST(MeasurementCodec, CsvErrorsNameTheField) {
  EXPECT_EQ(field_of([] { measurement_from_csv("t,x\n0,0\n0.001,nan\n", {}); }),
            "axes[0].output[1]");
  EXPECT_EQ(field_of([] { measurement_from_csv("x\n0\n1\n", {}); }), "sample_time_s");
  EXPECT_EQ(field_of([] { measurement_from_csv("t,x\n0,0\n0.001,1\n0.005,2\n", {}); }), "t[1]");
  EXPECT_EQ(field_of([] { measurement_from_csv("t,x\n0,0\n0.001\n", {}); }), "line 3");
  EXPECT_EQ(field_of([] { measurement_from_csv("t,x\n0,0\n0.001,abc\n", {}); }), "line 3");
  EXPECT_EQ(field_of([] {
              measurement_from_csv("t,x\n0,0\n0.001,1\n", {{"quantity", "jerk"}});
            }),
            "quantity");
  EXPECT_EQ(field_of([] {
              measurement_from_csv("t,x\n0,0\n0.001,1\n", {{"delay_samples", "-1"}});
            }),
            "delay_samples");
  EXPECT_EQ(field_of([] {
              measurement_from_csv("t,x\n0,0\n0.001,1\n", {{"sample_time_s", "0.002"}});
            }),
            "sample_time_s");
  EXPECT_EQ(field_of([] { measurement_from_csv("t,x.command\n0,0\n0.001,1\n", {}); }),
            "axes[0].output");
  // Without t the query gives the sample time.
  EXPECT_DOUBLE_EQ(measurement_from_csv("x\n0\n1\n", {{"sample_time_s", "0.01"}}).sample_time_s,
                   0.01);
}

TEST(LearnFromCodec, ReadsAndWrites) {
  const LearnFromSpec spec = learn_from_from_json({{"job_id", "j"},
                                                   {"measurement", "m"},
                                                   {"gain", 0.5},
                                                   {"regularization", 0.1},
                                                   {"update_model", false}});
  EXPECT_EQ(spec.job_id, "j");
  EXPECT_EQ(spec.measurement, "m");
  EXPECT_EQ(spec.gain, 0.5);
  EXPECT_EQ(spec.regularization, 0.1);
  EXPECT_FALSE(spec.update_model);
  EXPECT_EQ(learn_from_from_json(learn_from_to_json(spec)).gain, 0.5);
  EXPECT_EQ(field_of([] { learn_from_from_json({{"job_id", "j"}, {"gain", 1.5}}); }), "gain");
  EXPECT_EQ(field_of([] { learn_from_from_json({{"job_id", "j"}, {"gain", 0}}); }), "gain");
  EXPECT_EQ(field_of([] {
              learn_from_from_json({{"job_id", "j"}, {"regularization", -1}});
            }),
            "regularization");
  EXPECT_EQ(field_of([] { learn_from_from_json({{"gain", 0.5}}); }), "job_id");
}

TEST(JobCodecVersions, PlantVersionReachesTheResolver) {
  const json model = {
      {"type", "modal"},
      {"modes", {{{"frequency_hz", 20}, {"damping_ratio", 0.1}, {"alpha", 15791.4}, {"beta", 0}}}}};
  json job = {{"sample_time_s", 0.001},
              {"axes",
               {{{"name", "x"},
                 {"desired", std::vector<double>(50, 0.0)},
                 {"plant_id", "p"},
                 {"plant_version", 2}}}},
              {"spline", {{"control_points", 8}}}};
  std::optional<int> asked;
  const VersionedPlantResolver resolve =
      [&](const PlantReference& reference) -> std::optional<PlantModel> {
    asked = reference.version;
    if (reference.version && *reference.version > 2) return std::nullopt;
    return plant_model_from_json(model);
  };
  job_from_json(job, resolve);
  EXPECT_EQ(asked, 2);
  job["axes"][0]["plant_version"] = 3;
  EXPECT_EQ(field_of([&] { job_from_json(job, resolve); }), "axes[0].plant_version");
  // A front without versions refuses a version instead of ignoring it.
  const PlantResolver plain = [&](const std::string&) -> std::optional<PlantModel> {
    return plant_model_from_json(model);
  };
  EXPECT_EQ(field_of([&] { job_from_json(job, plain); }), "axes[0].plant_version");
  job["axes"][0].erase("plant_id");
  job["axes"][0]["plant"] = {{"model", model}};
  EXPECT_EQ(field_of([&] { job_from_json(job, resolve); }), "axes[0].plant_version");
  // learn_from is the REST service's to expand; the codec alone does not take it.
  json learn = {{"learn_from", {{"job_id", "j"}}}, {"sample_time_s", 0.001}, {"axes", job["axes"]}};
  learn["axes"][0].erase("plant_version");
  EXPECT_EQ(field_of([&] { job_from_json(learn, resolve); }), "learn_from");
}

TEST(ResultCodecLearning, LearningReportIsWritten) {
  CompensationResult result;
  result.sample_time_s = 0.001;
  AxisResult axis;
  axis.name = "x";
  axis.learning = LearningReport{.gain = 0.8,
                                 .regularization = 1e-6,
                                 .noise_rms = 1e-4,
                                 .error_rms = 0.01,
                                 .step_rms = 0.009,
                                 .projected_rms = 0.0095};
  result.axes.push_back(axis);
  const json object = result_to_json(result, "job");
  EXPECT_EQ(object["axes"][0]["learning"]["gain"], 0.8);
  EXPECT_EQ(object["axes"][0]["learning"]["projected_rms"], 0.0095);
  EXPECT_EQ(json::parse(result_to_json_text(result, "job")), object);
}

}  // namespace
}  // namespace quell::codec
