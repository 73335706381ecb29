// Claim 11 over REST: MIMO plants stored like any plant and used by a coupled group's
// plant_id, and identified from an FRF matrix (tests/reference/mimo_frf_reference.py: the exact
// FRF matrix of the H-frame of tests/data/coupled), against the real server.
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

json frf_reference() {
  return reference_json("mimo_frf_reference.json");
}

json coupled_reference() {
  return reference_json("coupled_reference.json");
}

json schema(const std::string& name) {
  return json::parse(read_text(kSchemaDir / name));
}

class MimoPlantsApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
};

json result_of(const ServerProcess& server, const json& job) {
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(accepted.status, 202) << accepted.body;
  if (accepted.status != 202) return json::object();
  const std::string id = json::parse(accepted.body).at("id");
  EXPECT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  return json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
}

void expect_refused(const ServerProcess& server, const std::string& target, const json& body,
                    const std::string& field, const std::string& problem) {
  const auto response = server.post(target, body.dump());
  EXPECT_EQ(response.status, 400) << response.body;
  const json error = json::parse(response.body).at("error");
  EXPECT_EQ(error.at("field"), field) << response.body;
  EXPECT_THAT(error.at("message").get<std::string>(), HasSubstr(problem));
}

TEST_F(MimoPlantsApiTest, IdentifiedPlantStoredAndUsedByIdMatchesTheInlineJob) {
  const fs::path data = dir_.path() / "data";
  std::string id;
  json by_id_result;
  json inline_job = hframe_job();
  {
    ServerProcess server(data);
    ASSERT_TRUE(server.started()) << server.banner();
    // Identify: POST the exact FRF matrix; the plant comes back as mimo_modal with its fit.
    const json posted = {{"name", "hframe-identified"}, {"model", frf_reference().at("exact")}};
    const auto created = server.post("/api/v1/plants", posted.dump());
    ASSERT_EQ(created.status, 201) << created.body;
    const json plant = json::parse(created.body);
    id = plant.at("id");
    EXPECT_EQ(plant.at("model").at("type"), "mimo_modal");
    EXPECT_EQ(plant.at("inputs"), 2);
    EXPECT_EQ(plant.at("outputs"), 2);
    ASSERT_EQ(plant.at("fit").at("per_channel").size(), 4u);
    for (const json& channel : plant.at("fit").at("per_channel"))
      EXPECT_LT(channel.at("relative_rms_error").get<double>(), 1e-6) << channel;
    const json plant_schema = schema("plant.schema.json");
    EXPECT_THAT(validate_schema(plant_schema, json{{"name", "x"}, {"model", plant.at("model")}}),
                IsEmpty());
    // Listed like any plant, with its input and output counts.
    const json list = json::parse(server.get("/api/v1/plants").body).at("plants");
    ASSERT_EQ(list.size(), 1u);
    EXPECT_EQ(list[0].at("inputs"), 2);

    json by_id = hframe_job();
    by_id["coupled"][0] = {{"axes", {"x", "y"}}, {"plant_id", id}};
    EXPECT_THAT(
        validate_schema(schema("job.schema.json"), by_id, {{"plant.schema.json", plant_schema}}),
        IsEmpty());
    by_id_result = result_of(server, by_id);
    inline_job["coupled"][0]["plant"] = {{"name", "hframe-identified"},
                                         {"model", plant.at("model")}};
    const json inline_result = result_of(server, inline_job);
    ASSERT_EQ(by_id_result.at("axes").size(), 2u);
    for (std::size_t a = 0; a < 2; ++a) {
      for (const char* series : {"control_points", "command", "predicted_output"})
        EXPECT_EQ(by_id_result["axes"][a][series], inline_result["axes"][a][series])
            << series << " of axis " << a << ": not bit for bit";
    }
    // The identified plant is the H-frame to 1e-6: the joint solve is the reference's.
    const json ref = coupled_reference();
    for (std::size_t a = 0; a < 2; ++a) {
      const json& got = by_id_result["axes"][a]["predicted_output"];
      const json& want = ref["axes"][a]["predicted_output"];
      double diff = 0, scale = 0;
      for (std::size_t k = 0; k < want.size(); ++k) {
        diff = std::max(diff, std::abs(got[k].get<double>() - want[k].get<double>()));
        scale = std::max(scale, std::abs(want[k].get<double>()));
      }
      EXPECT_LT(diff / scale, 1e-5) << "axis " << a;
    }
  }
  // A restart keeps the plant, and a job by its id runs on the same model.
  ServerProcess server(data);
  ASSERT_TRUE(server.started()) << server.banner();
  const auto stored = server.get("/api/v1/plants/" + id);
  ASSERT_EQ(stored.status, 200) << stored.body;
  EXPECT_EQ(json::parse(stored.body).at("inputs"), 2);
  // The job's record (its body pins plant_version 1 and keeps a copy of the plant) is read back.
  const auto before = server.get("/api/v1/jobs/" + by_id_result.at("job_id").get<std::string>());
  ASSERT_EQ(before.status, 200) << before.body;
  EXPECT_EQ(json::parse(before.body).at("status"), "succeeded");
  json by_id = hframe_job();
  by_id["coupled"][0] = {{"axes", {"x", "y"}}, {"plant_id", id}};
  const json again = result_of(server, by_id);
  for (std::size_t a = 0; a < 2; ++a)
    EXPECT_EQ(again["axes"][a]["control_points"], by_id_result["axes"][a]["control_points"]);
}

// A job queued by plant_id runs after a restart from its record's copy, even with the stored
// plant deleted in between (job_record.cpp's MIMO resolver).
TEST_F(MimoPlantsApiTest, QueuedJobRunsFromItsRecordsCopyAfterARestart) {
  const fs::path data = dir_.path() / "data";
  std::string job_id;
  {
    ServerProcess server(data, {"--workers", "0"});  // accepts, runs nothing
    ASSERT_TRUE(server.started()) << server.banner();
    const auto created = server.post("/api/v1/plants", hframe_job()["coupled"][0]["plant"].dump());
    ASSERT_EQ(created.status, 201) << created.body;
    const std::string id = json::parse(created.body).at("id");
    json by_id = hframe_job();
    by_id["coupled"][0] = {{"axes", {"x", "y"}}, {"plant_id", id}};
    const auto accepted = server.post("/api/v1/jobs", by_id.dump());
    ASSERT_EQ(accepted.status, 202) << accepted.body;
    job_id = json::parse(accepted.body).at("id");
    ASSERT_EQ(server.del("/api/v1/plants/" + id).status, 204);
  }
  ServerProcess server(data);
  ASSERT_TRUE(server.started()) << server.banner();
  ASSERT_EQ(server.wait_for_job(job_id).value("status", ""), "succeeded");
  const json result = json::parse(server.get("/api/v1/jobs/" + job_id + "/result").body);
  const json inline_result = result_of(server, hframe_job());
  EXPECT_EQ(result.at("axes"), inline_result.at("axes"));
}

TEST_F(MimoPlantsApiTest, StoredStateSpacePlantAndItsRefusals) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  const json hframe_plant = hframe_job()["coupled"][0]["plant"];
  const auto created = server.post("/api/v1/plants", hframe_plant.dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const json plant = json::parse(created.body);
  const std::string id = plant.at("id");
  EXPECT_EQ(plant.at("model"), hframe_plant.at("model"));
  EXPECT_EQ(plant.at("outputs"), 2);
  // The by-id job equals the inline one (tests/data/coupled's reference job) bit for bit.
  json by_id = hframe_job();
  by_id["coupled"][0] = {{"axes", {"x", "y"}}, {"plant_id", id}};
  const json a = result_of(server, by_id), b = result_of(server, hframe_job());
  EXPECT_EQ(a["axes"], b["axes"]);

  // An axis cannot use a MIMO plant, a group cannot use a single-axis one.
  const json one_axis = {
      {"name", "x"},
      {"model",
       {{"type", "modal"},
        {"modes",
         {{{"frequency_hz", 20}, {"damping_ratio", 0.1}, {"alpha", 15791.367}, {"beta", 0}}}}}}};
  const auto siso = server.post("/api/v1/plants", one_axis.dump());
  ASSERT_EQ(siso.status, 201) << siso.body;
  const std::string siso_id = json::parse(siso.body).at("id");
  json job = {
      {"sample_time_s", 0.001},
      {"axes",
       {{{"name", "x"}, {"desired", json::array({0.0, 0.1, 0.2, 0.3})}, {"plant_id", id}}}}};
  expect_refused(server, "/api/v1/jobs", job, "axes[0].plant_id", "is a MIMO plant");
  job = hframe_job();
  job["coupled"][0] = {{"axes", {"x", "y"}}, {"plant_id", siso_id}};
  expect_refused(server, "/api/v1/jobs", job, "coupled[0].plant_id", "single-axis plant");
  job["coupled"][0]["plant_id"] = "no-such-plant";
  expect_refused(server, "/api/v1/jobs", job, "coupled[0].plant_id", "unknown plant id");
  job["coupled"][0]["plant"] = hframe_plant;
  expect_refused(server, "/api/v1/jobs", job, "coupled[0]", "either plant or plant_id");
  // A stored MIMO plant is validated like an inline one; the field is the plant's.
  json bad = hframe_plant;
  bad["model"]["c"].erase(1);
  expect_refused(server, "/api/v1/plants", bad, "model.c", "one output per axis");
  // An FRF matrix: bad shapes and budgets name the field.
  json frf = {{"model", frf_reference().at("exact")}};
  frf["model"]["real"][1].erase(1);
  expect_refused(server, "/api/v1/plants", frf, "model.imag[1]", "channels");
  frf = {{"model", frf_reference().at("exact")}};
  frf["model"]["imag"][0][1].erase(3);
  expect_refused(server, "/api/v1/plants", frf, "model.imag[0][1]", "one frequency grid");
  json big = {{"type", "frf_matrix"}, {"modes", 2}};
  std::vector<double> f, ones;
  for (int k = 1; k <= 5001; ++k) f.push_back(0.1 * k), ones.push_back(1.0);
  big["frequency_hz"] = f;
  big["real"] = json::array({json::array({ones, ones}), json::array({ones, ones})});
  big["imag"] = big["real"];
  expect_refused(server, "/api/v1/plants", json{{"model", big}}, "model.frequency_hz",
                 "20004 values to fit");
  const auto bode = server.get("/api/v1/plants/" + id + "/frequency_response");
  EXPECT_EQ(bode.status, 400) << bode.body;
}

}  // namespace
}  // namespace quell::testing
