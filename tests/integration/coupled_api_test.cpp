// Claim 11 over REST against the real server: the H-frame job of tests/data/coupled (a coupled
// group with a MIMO racking plant) is solved jointly and matches the dense numpy reference
// (tests/reference/coupled_reference.py); refusals name the C2 field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "json_schema.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

json hframe_job() {
  return json::parse(read_text(kSharedTestData / "coupled" / "hframe_job.json"));
}

json reference() {
  return json::parse(
      read_text(kSharedTestData.parent_path() / "reference" / "coupled_reference.json"));
}

double max_rel_diff(const json& got, const json& want) {
  double diff = 0, scale = 0;
  for (std::size_t k = 0; k < want.size(); ++k) {
    diff = std::max(diff, std::abs(got[k].get<double>() - want[k].get<double>()));
    scale = std::max(scale, std::abs(want[k].get<double>()));
  }
  return diff / scale;
}

class CoupledApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
};

TEST_F(CoupledApiTest, JointSolveMatchesTheReferenceAndBeatsPerAxisFbs) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const json job = hframe_job();
  EXPECT_THAT(validate_schema(json::parse(read_text(kSchemaDir / "job.schema.json")), job,
                              {{"plant.schema.json",
                                json::parse(read_text(kSchemaDir / "plant.schema.json"))}}),
              IsEmpty());
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = json::parse(accepted.body).at("id");
  ASSERT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  const json result = json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
  EXPECT_THAT(validate_schema(json::parse(read_text(kSchemaDir / "result.schema.json")), result),
              IsEmpty());
  const json ref = reference();
  for (std::size_t a = 0; a < 2; ++a) {
    const json& axis = result.at("axes")[a];
    const json& want = ref.at("axes")[a];
    SCOPED_TRACE(axis.at("name").get<std::string>());
    EXPECT_LT(max_rel_diff(axis.at("control_points"), want.at("control_points")), 1e-6);
    EXPECT_LT(max_rel_diff(axis.at("predicted_output"), want.at("predicted_output")), 1e-6);
    EXPECT_NEAR(result["coupled"][0]["per_axis_fbs"][a].at("rms_error").get<double>(),
                want.at("per_axis_fbs_rms_error").get<double>(),
                1e-6 * want.at("per_axis_fbs_rms_error").get<double>());
  }
  // Y: the racking mode's response to X's command, which per-axis FBS leaves in (reference:
  // 0.0138 RMS per-axis, 0.000107 joint).
  const double joint_y = result["axes"][1]["metrics"]["rms_error"].get<double>();
  const double per_axis_y = result["coupled"][0]["per_axis_fbs"][1]["rms_error"].get<double>();
  EXPECT_LT(joint_y, per_axis_y / 50);
  const json& cross = result["coupled"][0]["cross_coupling"];
  ASSERT_EQ(cross.size(), 2u);
  EXPECT_EQ(cross[1]["output"], "y");
  EXPECT_NEAR(cross[1]["peak"].get<double>(),
              ref["cross_coupling"]["y_from_x"]["peak"].get<double>(),
              1e-6 * ref["cross_coupling"]["y_from_x"]["peak"].get<double>());
}

TEST_F(CoupledApiTest, RefusalsNameTheField) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const auto expect_refused = [&](const std::string& target, const json& body,
                                  const std::string& field, const std::string& problem) {
    const auto response = server.post(target, body.dump());
    EXPECT_EQ(response.status, 400) << response.body;
    const json error = json::parse(response.body).at("error");
    EXPECT_EQ(error.at("field"), field) << response.body;
    EXPECT_THAT(error.at("message").get<std::string>(), HasSubstr(problem));
  };
  json job = hframe_job();
  job["axes"][0]["plant_id"] = "stage-x";
  expect_refused("/api/v1/jobs", job, "axes[0].plant_id", "is in coupled[0]");
  job = hframe_job();
  job["coupled"][0]["plant"]["model"]["b"][0].push_back(0.0);
  expect_refused("/api/v1/jobs", job, "coupled[0].plant.model.b[1]",
                 "row has 2 entries, row 0 has 3");
  job = hframe_job();
  job["coupled"][0]["plant"]["model"]["c"].erase(1);
  expect_refused("/api/v1/jobs", job, "coupled[0].plant.model.c", "one output per axis");
  job = hframe_job();
  job["compare"] = {"zv"};
  expect_refused("/api/v1/jobs", job, "compare", "not evaluated on coupled axes");
  // A MIMO model inline as an axis plant (stored MIMO plants: mimo_plants_api_test.cpp).
  job = {
      {"sample_time_s", 0.001},
      {"axes", {{{"name", "x"}, {"desired", {0.0, 0.1}}, {"plant", job["coupled"][0]["plant"]}}}}};
  expect_refused("/api/v1/jobs", job, "axes[0].plant.model.type", "coupled[].plant");
}

}  // namespace
}  // namespace quell::testing
