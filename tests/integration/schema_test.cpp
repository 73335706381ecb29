// proto/schemas against real server responses (and the jobs of tests/data).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "json_schema.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::IsEmpty;

json schema(const char* name) {
  return json::parse(read_text(kSchemaDir / name));
}

std::string joined(const std::vector<std::string>& errors) {
  std::string text;
  for (const auto& error : errors) text += error + "\n";
  return text;
}

TEST(SchemaTest, ValidatorRejectsWhatTheSchemaForbids) {
  const json result = schema("result.schema.json");
  EXPECT_THAT(validate_schema(result, json::object()), ::testing::Not(IsEmpty()));
  const json plant = schema("plant.schema.json");
  EXPECT_THAT(validate_schema(plant, {{"model", {{"type", "modal"}, {"modes", "x"}}}}),
              ::testing::Not(IsEmpty()));
  EXPECT_THAT(validate_schema(
                  plant, {{"model", {{"type", "modal"}, {"modes", json::array()}}}, {"extra", 1}}),
              ::testing::Not(IsEmpty()));
}

TEST(SchemaTest, JobFilesMatchJobSchema) {
  const json job_schema = schema("job.schema.json");
  const SchemaFiles files{{"plant.schema.json", schema("plant.schema.json")}};
  for (const fs::path& path :
       {kServerData / "tiny_valid_job.json", kSharedTestData / "seed_butterfly_job.json",
        kSharedTestData / "seed_butterfly_limits_job.json"}) {
    const auto errors = validate_schema(job_schema, json::parse(read_text(path)), files);
    EXPECT_THAT(errors, IsEmpty()) << path << "\n" << joined(errors);
  }
  json bad = json::parse(read_text(kServerData / "tiny_valid_job.json"));
  bad["axes"][0]["desired"][3] = "x";
  EXPECT_THAT(validate_schema(job_schema, bad, files), ::testing::Not(IsEmpty()));

  // A limited look-ahead gives both W and B, as the service requires (job_codec_test).
  json limited = json::parse(read_text(kServerData / "tiny_valid_job.json"));
  limited["lookahead"] = {{"mode", "limited"}, {"window_samples", 100}, {"commit_samples", 40}};
  EXPECT_THAT(validate_schema(job_schema, limited, files), IsEmpty());
  for (const char* missing : {"window_samples", "commit_samples"}) {
    json half = limited;
    half["lookahead"].erase(missing);
    EXPECT_THAT(validate_schema(job_schema, half, files), ::testing::Not(IsEmpty())) << missing;
  }
  limited["lookahead"] = {{"mode", "full"}, {"window_samples", 100}};
  EXPECT_THAT(validate_schema(job_schema, limited, files), ::testing::Not(IsEmpty()));
}

TEST(SchemaTest, ServerResponsesMatchPlantAndResultSchemas) {
  TempDir dir;
  ServerProcess server(
      dir.path() / "data",
      {"--preload-seed", "--seed-plants", (kIntegrationData / "seed_table1_plants.json").string()});
  ASSERT_TRUE(server.started()) << server.banner();
  const json plant_schema = schema("plant.schema.json");
  const json result_schema = schema("result.schema.json");

  const json plants = json::parse(server.get("/api/v1/plants").body)["plants"];
  ASSERT_EQ(plants.size(), 2u);  // the two Table 1 plants, ids = names
  for (const json& plant : plants) {
    const auto errors = validate_schema(plant_schema, plant);
    EXPECT_THAT(errors, IsEmpty()) << joined(errors);
  }
  const json created = json::parse(server
                                       .post("/api/v1/plants", R"({"model": {"type": "zpk",
      "zeros": [], "poles": [[-10, 20], [-10, -20]], "gain": 500}})")
                                       .body);
  EXPECT_THAT(validate_schema(plant_schema, created), IsEmpty());

  // The preloaded seed job (2 axes, contour) and a tiny one-axis job.
  const json jobs = json::parse(server.get("/api/v1/jobs").body)["jobs"];
  ASSERT_EQ(jobs.size(), 1u);
  std::vector<std::string> ids{jobs[0]["id"]};
  ids.push_back(json::parse(server.post("/api/v1/jobs", tiny_job().dump()).body)["id"]);
  for (const std::string& id : ids) {
    ASSERT_EQ(server.wait_for_job(id)["status"], "succeeded");
    for (const char* query : {"", "?series=all"}) {
      const json result = json::parse(server.get("/api/v1/jobs/" + id + "/result" + query).body);
      const auto errors = validate_schema(result_schema, result);
      EXPECT_THAT(errors, IsEmpty()) << id << query << "\n" << joined(errors);
    }
  }
}

// C7: the request and every measurement response, for a job measured exactly as predicted.
TEST(SchemaTest, ServerResponsesMatchMeasurementSchema) {
  TempDir dir;
  ServerProcess server(dir.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const json files_schema = schema("measurement.schema.json");
  const SchemaFiles files{{"measurement.schema.json", files_schema},
                          {"plant.schema.json", schema("plant.schema.json")}};
  const auto check = [&](const std::string& definition, const json& value) {
    const json wrapper = {
        {"$ref", "measurement.schema.json" + (definition.empty() ? "" : "#/$defs/" + definition)}};
    const auto errors = validate_schema(wrapper, value, files);
    EXPECT_THAT(errors, IsEmpty()) << definition << "\n" << joined(errors);
  };
  const std::string id = json::parse(server.post("/api/v1/jobs", tiny_job().dump()).body)["id"];
  ASSERT_EQ(server.wait_for_job(id)["status"], "succeeded");
  const json result = json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
  const json body = {
      {"sample_time_s", result["sample_time_s"]},
      {"axes", {{{"name", "x"}, {"output", result["axes"][0]["predicted_output"]}}}}};
  check("", body);
  const std::string base = "/api/v1/jobs/" + id + "/measurements";
  const auto created = server.post(base, body.dump());
  ASSERT_EQ(created.status, 201) << created.body;
  check("record", json::parse(created.body));
  check("list", json::parse(server.get(base).body));
  const std::string mid = json::parse(created.body)["id"];
  check("record", json::parse(server.get(base + "/" + mid).body));
  check("plot", json::parse(server.get(base + "/" + mid + "/plot?max_points=50").body));
  // An invalid body is refused by the schema too.
  json bad = body;
  bad["axes"][0]["quantity"] = "velocity";
  const json wrapper = {{"$ref", "measurement.schema.json"}};
  EXPECT_THAT(validate_schema(wrapper, bad, files), ::testing::Not(IsEmpty()));
}

}  // namespace
}  // namespace quell::testing

namespace quell::testing {
namespace {

// proto/openapi.yaml describes every route the server has (paths relative to /api/v1).
TEST(SchemaTest, OpenApiNamesEveryRoute) {
  const std::string openapi = read_text(kSchemaDir.parent_path() / "openapi.yaml");
  for (const char* path :
       {"\n  /plants:", "\n  /plants/{id}:", "\n  /plants/{id}/frequency_response:", "\n  /jobs:",
        "\n  /jobs/{id}:", "\n  /jobs/{id}/result:", "\n  /jobs/{id}/result.gcode:",
        "\n  /jobs/{id}/plot/{series}:", "\n  /health:", "\n  /metrics:",
        "\n  /plants/{id}/versions:", "\n  /plants/{id}/versions/{version}:",
        "\n  /jobs/{id}/measurements:", "\n  /jobs/{id}/measurements/{mid}:",
        "\n  /jobs/{id}/measurements/{mid}/plot:", "\n  /series:", "\n  /series/{id}:"}) {
    EXPECT_NE(openapi.find(path), std::string::npos) << path;
  }
  for (const char* schema : {"schemas/plant.schema.json", "schemas/job.schema.json",
                             "schemas/result.schema.json", "schemas/measurement.schema.json"}) {
    EXPECT_NE(openapi.find(schema), std::string::npos) << schema;
  }
}

}  // namespace
}  // namespace quell::testing
