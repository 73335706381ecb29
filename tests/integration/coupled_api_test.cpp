// Claim 11 over REST against the real server: the H-frame job of tests/data/coupled (a coupled
// group with a MIMO racking plant) is solved jointly and matches the dense numpy reference
// (tests/reference/coupled_reference.py); refusals name the C2 field.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "coupled_data.hpp"
#include "json_schema.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

json reference() {
  return reference_json("coupled_reference.json");
}

double max_rel_diff(const json& got, const json& want) {
  double diff = 0, scale = 0;
  for (std::size_t k = 0; k < want.size(); ++k) {
    diff = std::max(diff, std::abs(got[k].get<double>() - want[k].get<double>()));
    scale = std::max(scale, std::abs(want[k].get<double>()));
  }
  return diff / scale;
}

/// Posts the job, waits for it and returns its C3 result (checked against the result schema),
/// or an empty object when it did not succeed.
json solved(ServerProcess& server, const json& job) {
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(accepted.status, 202) << accepted.body;
  if (accepted.status != 202) return json::object();
  const std::string id = json::parse(accepted.body).at("id");
  const std::string status = server.wait_for_job(id).value("status", "");
  EXPECT_EQ(status, "succeeded");
  if (status != "succeeded") return json::object();
  const json result = json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
  EXPECT_THAT(validate_schema(json::parse(read_text(kSchemaDir / "result.schema.json")), result),
              IsEmpty());
  return result;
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
  const json result = solved(server, job);
  ASSERT_TRUE(result.contains("coupled")) << result.dump();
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

// GET /plot/coupling (what the dashboard's coupled panel draws): one line per cross-coupling
// term, undecimated equal to the C3 series, decimated with the peaks kept, and as SVG.
TEST_F(CoupledApiTest, CouplingPlotIsTheResultsCrossCouplingSeries) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const auto accepted = server.post("/api/v1/jobs", hframe_job().dump());
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = json::parse(accepted.body).at("id");
  ASSERT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  const json cross = json::parse(
      server.get("/api/v1/jobs/" + id + "/result").body)["coupled"][0]["cross_coupling"];
  const std::string base = "/api/v1/jobs/" + id + "/plot/coupling";
  const json full = json::parse(server.get(base + "?max_points=100000").body);
  EXPECT_EQ(full["decimated"], false);
  ASSERT_EQ(full["axes"].size(), cross.size());
  for (std::size_t k = 0; k < cross.size(); ++k) {
    const json& line = full["axes"][k];
    EXPECT_EQ(line["output"], cross[k]["output"]);
    EXPECT_EQ(line["input"], cross[k]["input"]);
    EXPECT_EQ(line["name"], cross[k]["output"].get<std::string>() + " from " +
                                cross[k]["input"].get<std::string>());
    EXPECT_EQ(line["values"], cross[k]["series"]);
  }
  const json small = json::parse(server.get(base + "?max_points=40").body);
  EXPECT_EQ(small["t"].size(), 40u);
  for (std::size_t k = 0; k < cross.size(); ++k) {
    const auto values = small["axes"][k]["values"].get<std::vector<double>>();
    const auto series = cross[k]["series"].get<std::vector<double>>();
    EXPECT_EQ(*std::max_element(values.begin(), values.end()),
              *std::max_element(series.begin(), series.end()));
    EXPECT_EQ(*std::min_element(values.begin(), values.end()),
              *std::min_element(series.begin(), series.end()));
  }
  const auto svg = server.get(base + ".svg");
  EXPECT_EQ(svg.status, 200);
  EXPECT_THAT(svg.body, HasSubstr("y from x"));
}

TEST_F(CoupledApiTest, LimitedLookaheadMatchesTheWindowedReference) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const json ref = reference_json("coupled_limited_reference.json");
  const json& c = ref.at("cases")[0];
  json job = hframe_job();
  job["lookahead"] = {{"mode", "limited"},
                      {"window_samples", c.at("window_samples")},
                      {"commit_samples", c.at("commit_samples")}};
  const json result = solved(server, job);
  ASSERT_TRUE(result.contains("coupled")) << result.dump();
  const json& group = result.at("coupled")[0];
  EXPECT_EQ(group.at("lookahead"), json({{"mode", "limited"},
                                         {"window_samples", c.at("window_samples")},
                                         {"commit_samples", c.at("commit_samples")},
                                         {"windows", c.at("windows")}}));
  for (std::size_t a = 0; a < 2; ++a) {
    const json& want = c.at("axes")[a];
    SCOPED_TRACE(want.at("name").get<std::string>());
    EXPECT_LT(max_rel_diff(result["axes"][a].at("control_points"), want.at("control_points")),
              1e-6);
    EXPECT_NEAR(group["per_axis_fbs"][a].at("rms_error").get<double>(),
                want.at("per_axis_fbs_rms_error").get<double>(),
                1e-6 * want.at("per_axis_fbs_rms_error").get<double>());
  }
  // Limited joint FBS against limited per-axis FBS on Y (reference: 0.0138 -> 0.00011 RMS).
  EXPECT_LT(result["axes"][1]["metrics"]["rms_error"].get<double>(),
            group["per_axis_fbs"][1]["rms_error"].get<double>() / 50);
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
  job = hframe_job();
  job["lookahead"] = {{"mode", "limited"}, {"window_samples", 30}, {"commit_samples", 10}};
  expect_refused("/api/v1/jobs", job, "lookahead.window_samples",
                 "must cover one basis function support");
  // A MIMO model inline as an axis plant (stored MIMO plants: mimo_plants_api_test.cpp).
  job = {
      {"sample_time_s", 0.001},
      {"axes", {{{"name", "x"}, {"desired", {0.0, 0.1}}, {"plant", job["coupled"][0]["plant"]}}}}};
  expect_refused("/api/v1/jobs", job, "axes[0].plant.model.type", "coupled[].plant");
}

}  // namespace
}  // namespace quell::testing
