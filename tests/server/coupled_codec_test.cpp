// C2 "coupled" and C3 "coupled": the field mapping and one test per refusal.
#include <fstream>

#include <gtest/gtest.h>

#include "codec_test_support.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/mimo_codec.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using testing::expect_invalid;
using testing::json;

/// Two axes, x and y, coupled through one 2x2 modal plant: x's command drives a 25 Hz mode
/// seen on both outputs, y's a 40 Hz mode seen on y; G(0) = I, G_xy = 0.
json coupled_job() {
  json job = testing::valid_job();
  job["axes"] = json::array({testing::axis("x"), testing::axis("y")});
  for (auto& a : job["axes"]) a.erase("plant");
  const double w1 = 2 * M_PI * 25, w2 = 2 * M_PI * 40;
  job["coupled"] =
      json::array({{{"axes", {"x", "y"}},
                    {"plant",
                     {{"name", "gantry"},
                      {"model",
                       {{"type", "mimo_modal"},
                        {"modes", json::array({{{"frequency_hz", 25},
                                                {"damping_ratio", 0.05},
                                                {"input_shape", {w1 * w1, 0.0}},
                                                {"output_shape", {1.0, 0.2}}},
                                               {{"frequency_hz", 40},
                                                {"damping_ratio", 0.05},
                                                {"input_shape", {-0.2 * w2 * w2, w2 * w2}},
                                                {"output_shape", {0.0, 1.0}},
                                                {"output_velocity_shape", {0.0, 0.0}}}})}}}}}}});
  return job;
}

void expect_job_invalid(const json& job, const std::string& field, const std::string& problem) {
  expect_invalid([&] { job_from_json(job, no_stored_plants()); }, field, problem);
}

TEST(CoupledCodec, ReadsTheGroupAndItsModalPlant) {
  const CompensationJob job = job_from_json(coupled_job(), no_stored_plants());
  ASSERT_EQ(job.coupled.size(), 1u);
  EXPECT_EQ(job.coupled[0].axes, (std::vector<std::string>{"x", "y"}));
  const auto& modal = std::get<MimoModalModel>(job.coupled[0].plant);
  ASSERT_EQ(modal.modes.size(), 2u);
  EXPECT_DOUBLE_EQ(modal.modes[1].input_shape(1), std::pow(2 * M_PI * 40, 2));
  EXPECT_EQ(modal.modes[1].output_velocity_shape.size(), 2);
  EXPECT_EQ(modal.modes[0].output_velocity_shape.size(), 0);
}

TEST(CoupledCodec, ReadsTheHFrameStateSpaceJob) {
  std::ifstream in(std::string(QUELL_TEST_DATA_DIR) + "/coupled/hframe_job.json");
  const CompensationJob job = job_from_json(json::parse(in), no_stored_plants());
  const auto& ss = std::get<MimoStateSpaceModel>(job.coupled.at(0).plant);
  EXPECT_EQ(ss.b.rows(), 6);
  EXPECT_EQ(ss.b.cols(), 2);
  EXPECT_EQ(ss.c.rows(), 2);
  EXPECT_FALSE(ss.sample_time_s);
}

TEST(CoupledCodec, RefusesWhatItCannotUse) {
  json job = coupled_job();
  job["axes"][1]["plant"] = {{"model", testing::modal_model()}};
  expect_job_invalid(job, "axes[1].plant", "is in coupled[0], whose plant it uses");
  job = coupled_job();
  job["coupled"][0]["plant"]["model"]["type"] = "mimo";
  expect_job_invalid(job, "coupled[0].plant.model.type", "allowed: mimo_state_space, mimo_modal");
  job = coupled_job();
  job["coupled"][0]["plant"]["model"]["modes"][0]["input_shape"] = {1.0};
  expect_job_invalid(job, "coupled[0].plant.model.modes[0].input_shape",
                     "one value per axis of the group (2)");
  job = coupled_job();
  job["coupled"][0]["axes"][1] = "z";
  job["axes"][1]["plant"] = {{"model", testing::modal_model()}};
  expect_job_invalid(job, "coupled[0].axes[1]", "unknown axis 'z'");
  job = coupled_job();
  job["coupled"][0]["axs"] = 1;
  expect_job_invalid(job, "coupled[0].axs", "did you mean 'axes'");
  job = coupled_job();
  job["objective"] = {{"norm", "inf"}};  // still not joint
  expect_job_invalid(job, "objective.norm", "not available with coupled axes");
  // A MIMO model is not an axis plant.
  json plant = {{"model", {{"type", "mimo_modal"}, {"modes", json::array()}}}};
  expect_invalid([&] { plant_from_json(plant); }, "model.type", "coupled[].plant");
}

TEST(CoupledCodec, StoredMimoPlantRoundTripsAndIsUsedByPlantId) {
  json plant = coupled_job()["coupled"][0]["plant"];
  plant["model"]["modes"][0]["input_velocity_shape"] = {0.5, -0.25};
  const PlantRecord record = mimo_plant_from_json(plant);
  ASSERT_TRUE(record.mimo);
  EXPECT_EQ(mimo_axes(*record.mimo), 2);
  EXPECT_EQ(plant_to_json(record), plant);  // what is stored is what was posted
  const auto& mode = std::get<MimoModalModel>(*record.mimo).modes[0];
  EXPECT_EQ(mode.input_velocity_shape(1), -0.25);

  json by_id = coupled_job();
  by_id["coupled"][0] = {{"axes", {"x", "y"}}, {"plant_id", "gantry"}, {"plant_version", 1}};
  std::optional<PlantReference> asked;
  const MimoPlantResolver resolve_mimo =
      [&](const PlantReference& reference) -> std::optional<MimoPlantModel> {
    asked = reference;
    if (reference.id != "gantry") return std::nullopt;
    return record.mimo;
  };
  const CompensationJob job = job_from_json(by_id, VersionedPlantResolver{}, resolve_mimo);
  ASSERT_TRUE(asked);
  EXPECT_EQ(asked->version, 1);
  EXPECT_EQ(std::get<MimoModalModel>(job.coupled.at(0).plant).modes[0].input_velocity_shape(0),
            0.5);

  by_id["coupled"][0]["plant_id"] = "nothing";
  expect_invalid([&] { job_from_json(by_id, VersionedPlantResolver{}, resolve_mimo); },
                 "coupled[0].plant_version", "has no version 1");
  by_id["coupled"][0].erase("plant_version");
  expect_invalid([&] { job_from_json(by_id, VersionedPlantResolver{}, resolve_mimo); },
                 "coupled[0].plant_id", "unknown plant id 'nothing'");
  expect_job_invalid(by_id, "coupled[0].plant_id", "unknown plant id");  // no store at all
  by_id["coupled"][0]["plant"] = plant;
  expect_job_invalid(by_id, "coupled[0]", "either plant or plant_id");
  by_id["coupled"][0] = {{"axes", {"x", "y"}}};
  expect_job_invalid(by_id, "coupled[0].plant", "or give plant_id");
  // A resolver's refusal (an axis' id naming a MIMO plant) is reported at the axis' plant_id.
  json axis_job = testing::valid_job();
  axis_job["axes"][0].erase("plant");
  axis_job["axes"][0]["plant_id"] = "gantry";
  const VersionedPlantResolver refuse = [](const PlantReference&) -> std::optional<PlantModel> {
    throw InvalidInput("", "plant 'gantry' is a MIMO plant");
  };
  expect_invalid([&] { job_from_json(axis_job, refuse); }, "axes[0].plant_id", "MIMO plant");
  // Non-square or mis-sized stored plants name the model field.
  plant["model"]["modes"][1]["output_shape"] = {1.0};
  expect_invalid([&] { mimo_plant_from_json(plant); }, "model.modes[1].output_shape",
                 "one value per axis");
}

TEST(CoupledCodec, FrfMatrixReadsItsChannelsAndNamesBadOnes) {
  const json model = {{"type", "frf_matrix"},
                      {"frequency_hz", {1.0, 2.0, 3.0}},
                      {"real", {{{1, 2, 3}, {0, 0, 0}}, {{0, 0, 0}, {4, 5, 6}}}},
                      {"imag", {{{0, 0, 0}, {0, 0, 0}}, {{0, 0, 0}, {0, 0, -1}}}},
                      {"modes", 1}};
  const FrfMatrixInput input = read_frf_matrix(model);
  ASSERT_EQ(input.measurement.response.size(), 2u);
  EXPECT_EQ(input.measurement.response[1][1][2], std::complex<double>(6, -1));
  EXPECT_EQ(input.options.modes, 1);
  json bad = model;
  bad["real"][0][1] = {0, 0};
  expect_invalid([&] { read_frf_matrix(bad); }, "real[0][1]", "one frequency grid");
  bad = model;
  bad["imag"][1][0][2] = nullptr;
  expect_invalid([&] { read_frf_matrix(bad); }, "imag[1][0][2]", "number");
  bad = model;
  bad["imag"].erase(1);
  expect_invalid([&] { read_frf_matrix(bad); }, "imag", "rows");
  bad = model;
  bad["modes"] = 0;
  expect_invalid([&] { read_frf_matrix(bad); }, "modes", "");
}

TEST(CoupledCodec, ResultHasTheCouplingBlock) {
  const CompensationJob job = job_from_json(coupled_job(), no_stored_plants());
  const CompensationResult result = compensate(job);
  ASSERT_TRUE(result.succeeded()) << result.solver.message;
  const json c3 = json::parse(result_to_json_text(result, "j1", {}));
  ASSERT_EQ(c3.at("coupled").size(), 1u);
  const json& group = c3["coupled"][0];
  EXPECT_EQ(group.at("axes"), json({"x", "y"}));
  EXPECT_EQ(group.at("per_axis_fbs").size(), 2u);
  ASSERT_EQ(group.at("cross_coupling").size(), 2u);
  const json& yx = group["cross_coupling"][1];
  EXPECT_EQ(yx.at("output"), "y");
  EXPECT_EQ(yx.at("input"), "x");
  EXPECT_EQ(yx.at("series").size(), 201u);
  EXPECT_GT(yx.at("peak").get<double>(), 1e-3);  // the shared mode moves y with x's command
  EXPECT_EQ(group["cross_coupling"][0].at("peak").get<double>(), 0.0);  // G_xy = 0
  EXPECT_EQ(group.at("lookahead"), json({{"mode", "full"}}));
}

TEST(CoupledCodec, LimitedLookaheadIsReadAndReported) {
  json request = coupled_job();
  request["spline"] = {{"degree", 3}, {"knot_spacing_samples", 10}};  // supports of 40 samples
  request["lookahead"] = {{"mode", "limited"}, {"window_samples", 100}, {"commit_samples", 20}};
  const CompensationJob job = job_from_json(request, no_stored_plants());
  EXPECT_EQ(job.lookahead.mode, LookaheadMode::kLimited);
  const CompensationResult result = compensate(job);
  ASSERT_TRUE(result.succeeded()) << result.solver.message;
  const json c3 = json::parse(result_to_json_text(result, "j1", {}));
  const json& lookahead = c3.at("coupled").at(0).at("lookahead");
  EXPECT_EQ(lookahead.at("mode"), "limited");
  EXPECT_EQ(lookahead.at("window_samples"), 100);
  EXPECT_EQ(lookahead.at("commit_samples"), 20);
  EXPECT_GT(lookahead.at("windows").get<long>(), 1);
  request["lookahead"]["window_samples"] = 4;  // shorter than one basis function's support
  request["lookahead"]["commit_samples"] = 2;
  expect_job_invalid(request, "lookahead.window_samples", "must cover one basis function");
}

}  // namespace
}  // namespace quell::codec
