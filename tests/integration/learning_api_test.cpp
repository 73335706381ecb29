// "Learn from the machine" over REST against the real server: C7 measurements (refusals,
// JSON = CSV, durability), plant versions, learn_from jobs and their series.
//
// The "machine" is simulated here, independently of the service: the true plant of each axis
// is its Table 1 model with every mode's frequency x1.05 (alpha x1.05^2 and beta x1.05, so that
// the DC gain stays 1: the same plant on a 5 % faster time scale) and damping x0.7, driven by
// the returned command through core's exact ZOH discretization and simulate() from rest at the
// first command sample (the deviation form of the architecture, step 3).
#include <cmath>
#include <csignal>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "json_schema.hpp"
#include "quell/filter.hpp"
#include "quell/plant.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

json body_of(const client::Response& response) {
  return json::parse(response.body);
}

std::vector<double> numbers(const json& values) {
  return values.get<std::vector<double>>();
}

// The Table 1 plant as the machine really is (see the file comment).
ModalModel true_plant(const json& c1_model) {
  ModalModel truth;
  for (const json& mode : c1_model.at("modes")) {
    truth.modes.push_back({.frequency_hz = mode["frequency_hz"].get<double>() * 1.05,
                           .damping_ratio = mode["damping_ratio"].get<double>() * 0.7,
                           .alpha = mode["alpha"].get<double>() * 1.05 * 1.05,
                           .beta = mode["beta"].get<double>() * 1.05});
  }
  return truth;
}

// The truth's response to `command` from rest at command[0], `delay` samples late (the first
// samples of the record then still show the rest position).
std::vector<double> run_machine(const ModalModel& truth, const std::vector<double>& command,
                                double sample_time_s, long delay = 0) {
  const LinearSystem plant = discretize_zoh(to_state_space(PlantModel(truth)), sample_time_s);
  Eigen::VectorXd u(static_cast<Eigen::Index>(command.size()));
  for (std::size_t k = 0; k < command.size(); ++k)
    u[static_cast<Eigen::Index>(k)] = command[k] - command[0];
  const Eigen::VectorXd y = simulate(plant, u);
  std::vector<double> measured(command.size(), command[0]);
  for (std::size_t k = static_cast<std::size_t>(delay); k < command.size(); ++k) {
    measured[k] = command[0] + y[static_cast<Eigen::Index>(k - static_cast<std::size_t>(delay))];
  }
  return measured;
}

double rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

json seed_small_job() {
  return json::parse(read_text(kSharedTestData / "seed_butterfly_job_small.json"));
}

std::string run_job(const ServerProcess& server, const json& job) {
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = body_of(accepted).value("id", "");
  EXPECT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  return id;
}

json full_result(const ServerProcess& server, const std::string& id) {
  return body_of(server.get("/api/v1/jobs/" + id + "/result?series=all"));
}

// A C7 body measuring every axis of `result` on the truths (one per axis, in order).
json measurement_of(const json& result, const std::vector<ModalModel>& truths, long delay = 0) {
  json body = {{"sample_time_s", result["sample_time_s"]}, {"axes", json::array()}};
  for (std::size_t a = 0; a < result["axes"].size(); ++a) {
    const json& axis = result["axes"][a];
    body["axes"].push_back({{"name", axis["name"]},
                            {"output", run_machine(truths[a], numbers(axis["command"]),
                                                   result["sample_time_s"].get<double>(), delay)}});
  }
  return body;
}

std::vector<ModalModel> truths_of(const json& job) {
  std::vector<ModalModel> truths;
  for (const json& axis : job["axes"]) truths.push_back(true_plant(axis["plant"]["model"]));
  return truths;
}

json schema(const char* name) {
  return json::parse(read_text(kSchemaDir / name));
}

// Validates `value` against a definition of measurement.schema.json ("" for the request).
std::vector<std::string> check_measurement_schema(const std::string& definition,
                                                  const json& value) {
  const SchemaFiles files{{"measurement.schema.json", schema("measurement.schema.json")},
                          {"plant.schema.json", schema("plant.schema.json")}};
  const json wrapper = {
      {"$ref", "measurement.schema.json" + (definition.empty() ? "" : "#/$defs/" + definition)}};
  return validate_schema(wrapper, value, files);
}

std::string joined(const std::vector<std::string>& errors) {
  std::string text;
  for (const auto& error : errors) text += error + "\n";
  return text;
}

class LearningApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
};

// Every refusal names its field and stores nothing.
TEST_F(LearningApiTest, RefusedMeasurementsNameTheFieldAndStoreNothing) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  json job = tiny_job();
  json y = job["axes"][0];
  y["name"] = "y";
  job["axes"].push_back(y);
  const std::string id = run_job(server, job);
  const json result = full_result(server, id);
  const std::size_t samples = result["axes"][0]["command"].size();
  ASSERT_GT(samples, 40u);
  json good = {{"sample_time_s", result["sample_time_s"]}, {"axes", json::array()}};
  for (const json& axis : result["axes"]) {
    good["axes"].push_back({{"name", axis["name"]}, {"output", axis["predicted_output"]}});
  }
  const std::string list = "/api/v1/jobs/" + id + "/measurements";

  struct Case {
    std::string what;
    json body;
    std::string field;
    std::string message_part;
  };
  std::vector<Case> cases;
  {
    json body = good;
    body["axes"][0]["output"].erase(body["axes"][0]["output"].size() - 1);
    cases.push_back({"short output", body, "axes[0].output", std::to_string(samples - 1)});
    cases.back().message_part =
        std::to_string(samples - 1) + " samples; the job's command has " + std::to_string(samples);
  }
  {
    json body = good;
    body["axes"][1]["output"][17] = nullptr;  // JSON cannot carry NaN; null is its stand-in
    cases.push_back({"null sample", body, "axes[1].output[17]", ""});
  }
  {
    json body = good;
    body["sample_time_s"] = result["sample_time_s"].get<double>() * 1.001;
    cases.push_back({"other sample time", body, "sample_time_s", "sampled at"});
  }
  {
    json body = good;
    body["job_id"] = "0123456789abcdef";
    cases.push_back({"another job's id", body, "job_id", "belongs to another job"});
  }
  {
    json body = good;
    body["axes"][1]["name"] = "z";
    cases.push_back({"unknown axis", body, "axes[1].name", "no axis 'z'"});
  }
  {
    json body = good;
    body["axes"].erase(1);
    cases.push_back({"missing axis", body, "axes", "'y'"});
  }
  {
    json body = good;
    body["axes"][1]["name"] = "x";
    cases.push_back({"axis twice", body, "axes[1].name", "twice"});
  }
  {
    json body = good;
    body["delay_samples"] = -1;
    cases.push_back({"negative delay", body, "delay_samples", ""});
  }
  {
    json body = good;
    body["delay_samples"] = samples / 2 + 1;
    cases.push_back({"delay over half", body, "delay_samples", "half"});
  }
  {
    json body = good;
    body["axes"][0]["command"] = json::array({0.0, 1.0});
    cases.push_back({"short command", body, "axes[0].command", "2 samples"});
  }
  for (const Case& c : cases) {
    const auto refused = server.post(list, c.body.dump());
    ASSERT_EQ(refused.status, 400) << c.what << ": " << refused.body;
    const json error = body_of(refused)["error"];
    EXPECT_EQ(error["field"], c.field) << c.what;
    EXPECT_EQ(error["code"], "invalid_field") << c.what;
    EXPECT_THAT(error["message"].get<std::string>(), HasSubstr(c.message_part)) << c.what;
  }
  // NaN reaches the service through CSV.
  std::string csv = "t,x,y\n";
  for (std::size_t k = 0; k < samples; ++k) {
    csv += json(static_cast<double>(k) * 0.001).dump() + "," +
           (k == 17 ? std::string("nan") : result["axes"][0]["predicted_output"][k].dump()) + "," +
           result["axes"][1]["predicted_output"][k].dump() + "\n";
  }
  const auto nan = server.post(list, csv, {{"Content-Type", "text/csv"}});
  ASSERT_EQ(nan.status, 400) << nan.body;
  EXPECT_EQ(body_of(nan)["error"]["field"], "axes[0].output[17]");

  EXPECT_EQ(server.post("/api/v1/jobs/0123456789abcdef/measurements", good.dump()).status, 404);
  EXPECT_EQ(body_of(server.get(list))["measurements"], json::array());  // nothing stored
  EXPECT_EQ(server.post(list, good.dump()).status, 201);  // the same body, fixed, is taken
  EXPECT_EQ(body_of(server.get(list))["measurements"].size(), 1u);
}

TEST_F(LearningApiTest, MeasurementOfAJobThatHasNotSucceededIsAConflict) {
  ServerProcess server(dir_.path() / "data", {"--workers", "0"});  // jobs stay queued
  ASSERT_TRUE(server.started());
  const std::string id = body_of(server.post("/api/v1/jobs", tiny_job().dump()))["id"];
  const json body = {{"sample_time_s", 0.001},
                     {"axes", {{{"name", "x"}, {"output", std::vector<double>(201, 0.0)}}}}};
  const auto refused = server.post("/api/v1/jobs/" + id + "/measurements", body.dump());
  EXPECT_EQ(refused.status, 409) << refused.body;
  EXPECT_EQ(body_of(refused)["error"]["code"], "not_succeeded");
}

// A job run under a larger budget, measured after a restart with a smaller one (a job over the
// budget, settle hold included, is refused at submission): the measurement is refused by the
// budget in force, naming the field.
TEST_F(LearningApiTest, MeasurementOverTheJobBudgetIsRefused) {
  json job = tiny_job();
  job["settle_s"] = 0.05;  // 50 more samples of hold
  std::string id;
  json result;
  {
    ServerProcess first(dir_.path() / "data");
    ASSERT_TRUE(first.started());
    id = run_job(first, job);
    result = full_result(first, id);
  }
  ServerProcess server(dir_.path() / "data", {"--max-samples", "201"});
  ASSERT_TRUE(server.started());
  ASSERT_GT(result["axes"][0]["command"].size(), 201u);
  const json body = {
      {"sample_time_s", 0.001},
      {"axes", {{{"name", "x"}, {"output", result["axes"][0]["predicted_output"]}}}}};
  const auto refused = server.post("/api/v1/jobs/" + id + "/measurements", body.dump());
  ASSERT_EQ(refused.status, 400) << refused.body;
  EXPECT_EQ(body_of(refused)["error"]["field"], "axes[0].output");
  EXPECT_THAT(body_of(refused)["error"]["message"].get<std::string>(), HasSubstr("at most 201"));
}

// The same data as JSON and as CSV (each number printed so that it parses back exactly) give
// the same record; the record and the list match the schema.
TEST_F(LearningApiTest, JsonAndCsvGiveTheSameRecord) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  const json job = seed_small_job();
  const std::string id = run_job(server, job);
  const json result = full_result(server, id);
  json body = measurement_of(result, truths_of(job));
  body["delay_samples"] = 0;
  const std::string list = "/api/v1/jobs/" + id + "/measurements";
  const auto from_json = server.post(list, body.dump());
  ASSERT_EQ(from_json.status, 201) << from_json.body;

  std::string csv = "t,x.output,y.output\n";
  const std::size_t samples = body["axes"][0]["output"].size();
  for (std::size_t k = 0; k < samples; ++k) {
    csv += json(static_cast<double>(k) * 0.001).dump() + "," + body["axes"][0]["output"][k].dump() +
           "," + body["axes"][1]["output"][k].dump() + "\n";
  }
  const auto from_csv = server.post(list + "?delay_samples=0", csv, {{"Content-Type", "text/csv"}});
  ASSERT_EQ(from_csv.status, 201) << from_csv.body;

  json a = body_of(from_json), b = body_of(from_csv);
  EXPECT_NE(a["id"], b["id"]);
  for (json* record : {&a, &b}) {
    EXPECT_THAT(check_measurement_schema("record", *record), IsEmpty())
        << joined(check_measurement_schema("record", *record));
    record->erase("id");
    record->erase("created_at");
    // A stored plant would get one version per measurement; these plants are inline.
  }
  EXPECT_EQ(a, b);
  EXPECT_EQ(a["samples"], samples);
  EXPECT_EQ(a["delay"]["samples"], 0);
  EXPECT_EQ(a["delay"]["estimated"], false);
  EXPECT_EQ(a["axes"][0]["command_source"], "job");
  EXPECT_THAT(check_measurement_schema("", body), IsEmpty());

  const json stored = body_of(server.get(list));
  ASSERT_EQ(stored["measurements"].size(), 2u);  // oldest first
  EXPECT_EQ(stored["measurements"][0]["id"], body_of(from_json)["id"]);
  EXPECT_THAT(check_measurement_schema("list", stored), IsEmpty())
      << joined(check_measurement_schema("list", stored));

  const std::string mid = body_of(from_json)["id"];
  const json detail = body_of(server.get(list + "/" + mid));
  EXPECT_EQ(detail["axes"][0]["output"], body["axes"][0]["output"]);
  EXPECT_EQ(detail["axes"][0]["command"], result["axes"][0]["command"]);
  EXPECT_THAT(check_measurement_schema("record", detail), IsEmpty());

  const auto plot = server.get(list + "/" + mid + "/plot?max_points=200");
  ASSERT_EQ(plot.status, 200) << plot.body;
  const json overlay = body_of(plot);
  EXPECT_THAT(check_measurement_schema("plot", overlay), IsEmpty())
      << joined(check_measurement_schema("plot", overlay));
  EXPECT_EQ(overlay["t"].size(), 200u);
  ASSERT_EQ(overlay["axes"].size(), 2u);
  EXPECT_EQ(overlay["axes"][1]["measured"].size(), 200u);
  EXPECT_EQ(server.get(list + "/0123456789abcdef").status, 404);
}

// The measured tracking error is desired - the measured output aligned by the delay: computed
// the same way in the test from the simulated machine, it must agree. Once with a known delay
// given, once without delay in the data and none given (estimated).
TEST_F(LearningApiTest, MeasuredTrackingErrorIsDesiredMinusAlignedMeasurement) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  const json job = seed_small_job();
  const std::string id = run_job(server, job);
  const json result = full_result(server, id);
  for (const long delay : {3L, 0L}) {
    json body = measurement_of(result, truths_of(job), delay);
    if (delay > 0) body["delay_samples"] = delay;
    const auto created = server.post("/api/v1/jobs/" + id + "/measurements", body.dump());
    ASSERT_EQ(created.status, 201) << created.body;
    const json record = body_of(created);
    EXPECT_EQ(record["delay"]["estimated"], delay == 0);
    EXPECT_EQ(record["delay"]["samples"], delay) << record["delay"].dump();
    for (std::size_t a = 0; a < 2; ++a) {
      // The undelayed truth (the last `delay` samples are the model's fill-in: a small part).
      const std::vector<double> desired = numbers(result["axes"][a]["desired"]);
      const std::vector<double> truth =
          run_machine(truths_of(job)[a], numbers(result["axes"][a]["command"]), 0.001);
      const double expected = rms_difference(desired, truth);
      EXPECT_NEAR(record["axes"][a]["measured"]["rms_error"].get<double>(), expected,
                  0.05 * expected)
          << a;
      EXPECT_NEAR(record["axes"][a]["predicted"]["rms_error"].get<double>(),
                  rms_difference(desired, numbers(result["axes"][a]["predicted_output"])), 1e-12);
      EXPECT_EQ(record["axes"][a]["model_update"]["status"], "refined") << record.dump();
    }
  }
}

TEST_F(LearningApiTest, MeasurementAndPlantVersionSurviveARestart) {
  const fs::path data = dir_.path() / "data";
  std::string id, mid, plant_id;
  json record, versions;
  {
    ServerProcess server(data);
    ASSERT_TRUE(server.started());
    json job = seed_small_job();
    const std::vector<ModalModel> truths = truths_of(job);
    plant_id = body_of(server.post("/api/v1/plants", job["axes"][0]["plant"].dump()))["id"];
    job["axes"][0].erase("plant");
    job["axes"][0]["plant_id"] = plant_id;
    id = run_job(server, job);
    const auto created = server.post("/api/v1/jobs/" + id + "/measurements",
                                     measurement_of(full_result(server, id), truths).dump());
    ASSERT_EQ(created.status, 201) << created.body;
    mid = body_of(created)["id"];
    record = body_of(server.get("/api/v1/jobs/" + id + "/measurements/" + mid));
    versions = body_of(server.get("/api/v1/plants/" + plant_id + "/versions"));
    ASSERT_EQ(versions["versions"].size(), 2u) << created.body;
    EXPECT_EQ(server.stop(SIGKILL), 128 + SIGKILL);  // no chance to flush anything late
  }
  ServerProcess again(data);
  ASSERT_TRUE(again.started());
  EXPECT_EQ(body_of(again.get("/api/v1/jobs/" + id + "/measurements/" + mid)), record);
  EXPECT_EQ(body_of(again.get("/api/v1/jobs/" + id + "/measurements"))["measurements"].size(), 1u);
  EXPECT_EQ(body_of(again.get("/api/v1/plants/" + plant_id + "/versions")), versions);
  EXPECT_EQ(body_of(again.get("/api/v1/plants/" + plant_id))["version"], 2);
}

// POST plant (version 1), a job with plant_id records version 1; a measurement whose truth
// differs stores version 2; version 1 stays readable; a later job uses version 2 unless it
// asks for 1.
TEST_F(LearningApiTest, RefinedPlantBecomesANewVersion) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  json job = seed_small_job();
  const std::vector<ModalModel> truths = truths_of(job);
  const auto created_plant = server.post("/api/v1/plants", job["axes"][0]["plant"].dump());
  ASSERT_EQ(created_plant.status, 201);
  const json posted_model = body_of(created_plant)["model"];
  EXPECT_EQ(body_of(created_plant)["version"], 1);
  const std::string plant_id = body_of(created_plant)["id"];
  job["axes"][0].erase("plant");
  job["axes"][0]["plant_id"] = plant_id;

  const std::string first = run_job(server, job);
  const json plant_ref = {{"id", plant_id}, {"version", 1}};
  EXPECT_EQ(body_of(server.get("/api/v1/jobs/" + first))["axes"][0]["plant"], plant_ref);
  const json result = full_result(server, first);
  EXPECT_EQ(result["axes"][0]["plant"], plant_ref);
  EXPECT_FALSE(result["axes"][1].contains("plant"));  // inline plant
  EXPECT_THAT(validate_schema(schema("result.schema.json"), result), IsEmpty());

  const auto measured =
      server.post("/api/v1/jobs/" + first + "/measurements", measurement_of(result, truths).dump());
  ASSERT_EQ(measured.status, 201) << measured.body;
  const json update = body_of(measured)["axes"][0]["model_update"];
  ASSERT_EQ(update["status"], "refined") << update.dump();
  EXPECT_EQ(update["plant_id"], plant_id);
  EXPECT_EQ(update["version"], 2);
  EXPECT_EQ(update["from_version"], 1);
  EXPECT_LT(update["prediction_error_after"]["rms"].get<double>(),
            update["prediction_error_before"]["rms"].get<double>());
  // The inline plant of y is refined too, but has no stored plant to version.
  EXPECT_FALSE(body_of(measured)["axes"][1]["model_update"].contains("version"));

  const json plant = body_of(server.get("/api/v1/plants/" + plant_id));
  EXPECT_EQ(plant["version"], 2);
  EXPECT_EQ(plant["model"], update["model"]);
  EXPECT_NE(plant["model"], posted_model);
  EXPECT_THAT(validate_schema(schema("plant.schema.json"), plant), IsEmpty());
  const json versions = body_of(server.get("/api/v1/plants/" + plant_id + "/versions"));
  ASSERT_EQ(versions["versions"].size(), 2u);
  EXPECT_EQ(versions["versions"][0]["source"]["kind"], "posted");
  EXPECT_EQ(versions["versions"][1]["source"]["kind"], "measurement");
  EXPECT_EQ(versions["versions"][1]["source"]["job_id"], first);
  EXPECT_EQ(versions["versions"][1]["source"]["measurement_id"], body_of(measured)["id"]);
  EXPECT_EQ(versions["versions"][1]["source"]["from_version"], 1);
  const json version1 = body_of(server.get("/api/v1/plants/" + plant_id + "/versions/1"));
  EXPECT_EQ(version1["model"], posted_model);
  EXPECT_EQ(server.get("/api/v1/plants/" + plant_id + "/versions/3").status, 404);

  const std::string second = run_job(server, job);
  EXPECT_EQ(body_of(server.get("/api/v1/jobs/" + second))["axes"][0]["plant"]["version"], 2);
  job["axes"][0]["plant_version"] = 1;
  const std::string pinned = run_job(server, job);
  EXPECT_EQ(body_of(server.get("/api/v1/jobs/" + pinned))["axes"][0]["plant"]["version"], 1);
  // Version 1 solves the same problem as the first job: the same command.
  EXPECT_EQ(full_result(server, pinned)["axes"][0]["command"], result["axes"][0]["command"]);
  job["axes"][0]["plant_version"] = 7;
  const auto refused = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(refused.status, 400);
  EXPECT_EQ(body_of(refused)["error"]["field"], "axes[0].plant_version");

  EXPECT_EQ(server.del("/api/v1/plants/" + plant_id).status, 204);
  EXPECT_EQ(server.get("/api/v1/plants/" + plant_id + "/versions").status, 404);
}

// The loop: job -> measured on the (different) truth -> learn_from job, whose command tracks
// better on the truth; the series lists both.
TEST_F(LearningApiTest, LearnFromImprovesTrackingOnTheTrueMachine) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  const json job = seed_small_job();
  const std::vector<ModalModel> truths = truths_of(job);
  const std::string source = run_job(server, job);
  const json source_result = full_result(server, source);

  // Refusals before any measurement exists.
  const auto no_measurement =
      server.post("/api/v1/jobs", json({{"learn_from", {{"job_id", source}}}}).dump());
  ASSERT_EQ(no_measurement.status, 400) << no_measurement.body;
  EXPECT_EQ(body_of(no_measurement)["error"]["field"], "learn_from.measurement");
  const auto unknown =
      server.post("/api/v1/jobs", json({{"learn_from", {{"job_id", "0123456789abcdef"}}}}).dump());
  ASSERT_EQ(unknown.status, 400);
  EXPECT_EQ(body_of(unknown)["error"]["field"], "learn_from.job_id");

  // The latency of the measurement chain is known (2 samples): given, as the API advises.
  json run = measurement_of(source_result, truths, 2);
  run["delay_samples"] = 2;
  const auto measured = server.post("/api/v1/jobs/" + source + "/measurements", run.dump());
  ASSERT_EQ(measured.status, 201) << measured.body;
  const std::string mid = body_of(measured)["id"];

  const json learn = {{"learn_from", {{"job_id", source}}}};
  EXPECT_THAT(validate_schema(schema("job.schema.json"), learn,
                              {{"plant.schema.json", schema("plant.schema.json")}}),
              IsEmpty());
  for (const auto& [change, field] : std::vector<std::pair<json, std::string>>{
           {{{"spline", {{"degree", 5}, {"control_points", 40}}}}, "spline"},
           {{{"lookahead",
              {{"mode", "limited"}, {"window_samples", 400}, {"commit_samples", 100}}}},
            "lookahead.mode"},
           {{{"sample_time_s", 0.002}}, "sample_time_s"},
           {{{"learn_from", {{"job_id", source}, {"gain", 1.5}}}}, "learn_from.gain"}}) {
    json bad = learn;
    for (const auto& [key, value] : change.items()) bad[key] = value;
    const auto refused = server.post("/api/v1/jobs", bad.dump());
    ASSERT_EQ(refused.status, 400) << field << ": " << refused.body;
    EXPECT_EQ(body_of(refused)["error"]["field"], field);
  }
  // A measurement of another job is not this job's.
  const std::string other = run_job(server, job);
  const auto other_measured =
      server.post("/api/v1/jobs/" + other + "/measurements",
                  measurement_of(full_result(server, other), truths).dump());
  ASSERT_EQ(other_measured.status, 201);
  const auto foreign = server.post(
      "/api/v1/jobs",
      json({{"learn_from", {{"job_id", source}, {"measurement", body_of(other_measured)["id"]}}}})
          .dump());
  ASSERT_EQ(foreign.status, 400);
  EXPECT_EQ(body_of(foreign)["error"]["field"], "learn_from.measurement");
  EXPECT_THAT(body_of(foreign)["error"]["message"].get<std::string>(), HasSubstr("belongs to"));

  const std::string next = run_job(server, learn);
  const json next_result = full_result(server, next);
  EXPECT_THAT(validate_schema(schema("result.schema.json"), next_result), IsEmpty())
      << joined(validate_schema(schema("result.schema.json"), next_result));
  EXPECT_EQ(next_result["series_id"], source);
  EXPECT_EQ(next_result["learn_from"]["job_id"], source);
  EXPECT_EQ(next_result["learn_from"]["measurement"], mid);
  for (std::size_t a = 0; a < 2; ++a) {
    const json& axis = next_result["axes"][a];
    ASSERT_TRUE(axis.contains("learning")) << a;
    EXPECT_EQ(axis["learning"]["source_job"], source);
    EXPECT_EQ(axis["learning"]["measurement"], mid);
    const std::vector<double> desired = numbers(axis["desired"]);
    const double before = rms_difference(
        desired, run_machine(truths[a], numbers(source_result["axes"][a]["command"]), 0.001));
    const double after =
        rms_difference(desired, run_machine(truths[a], numbers(axis["command"]), 0.001));
    EXPECT_LT(after, before) << "axis " << a;
    // The source job's RMS tracking error on the truth is what the learning step started from.
    EXPECT_NEAR(axis["learning"]["error_rms"].get<double>(), before, 0.1 * before) << a;
  }

  const json series = body_of(server.get("/api/v1/series/" + source));
  ASSERT_EQ(series["jobs"].size(), 2u) << series.dump();
  EXPECT_EQ(series["jobs"][0]["job_id"], source);
  EXPECT_EQ(series["jobs"][0]["iteration"], 0);
  EXPECT_EQ(series["jobs"][1]["job_id"], next);
  EXPECT_EQ(series["jobs"][1]["iteration"], 1);
  EXPECT_EQ(series["jobs"][0]["measurement"], mid);
  EXPECT_TRUE(series["jobs"][0]["axes"][0].contains("measured_rms_error"));
  EXPECT_TRUE(series["jobs"][1]["axes"][0].contains("learning"));
  const json listed = body_of(server.get("/api/v1/series"));
  bool found = false;
  for (const json& entry : listed["series"]) {
    if (entry["id"] == source) {
      found = true;
      EXPECT_EQ(entry["jobs"], 2);
      EXPECT_EQ(entry["newest"]["job_id"], next);
    }
  }
  EXPECT_TRUE(found) << listed.dump();
  EXPECT_EQ(body_of(server.get("/api/v1/jobs/" + next))["iteration"], 1);
}

// An acceleration measurement has no measured position: no measured tracking error, the plot
// is in accelerations, and a learn_from job says where its e_k came from. Without
// update_model the next job keeps the source's stored plant version.
TEST_F(LearningApiTest, AccelerationMeasurementAndLearnFromWithoutModelUpdate) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  json job = tiny_job();
  const ModalModel truth = true_plant(job["axes"][0]["plant"]["model"]);
  const std::string plant_id =
      body_of(server.post("/api/v1/plants", job["axes"][0]["plant"].dump()))["id"];
  job["axes"][0].erase("plant");
  job["axes"][0]["plant_id"] = plant_id;
  const std::string source = run_job(server, job);
  const json result = full_result(server, source);
  const double ts = result["sample_time_s"].get<double>();
  const std::vector<double> position =
      run_machine(truth, numbers(result["axes"][0]["command"]), ts);
  std::vector<double> acceleration(position.size(), 0.0);
  for (std::size_t k = 1; k + 1 < position.size(); ++k) {
    acceleration[k] = (position[k + 1] - 2 * position[k] + position[k - 1]) / (ts * ts);
  }
  const json body = {
      {"sample_time_s", ts},
      {"delay_samples", 0},
      {"axes", {{{"name", "x"}, {"quantity", "acceleration"}, {"output", acceleration}}}}};
  const auto created = server.post("/api/v1/jobs/" + source + "/measurements", body.dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const json record = body_of(created);
  EXPECT_EQ(record["axes"][0]["quantity"], "acceleration");
  EXPECT_FALSE(record["axes"][0].contains("measured"));
  const json plot = body_of(server.get("/api/v1/jobs/" + source + "/measurements/" +
                                       record["id"].get<std::string>() + "/plot"));
  EXPECT_EQ(plot["axes"][0]["quantity"], "acceleration");

  const json learn = {{"learn_from", {{"job_id", source}, {"update_model", false}}}};
  const std::string next = run_job(server, learn);
  const json plant_ref = {{"id", plant_id}, {"version", 1}};
  EXPECT_EQ(body_of(server.get("/api/v1/jobs/" + next))["axes"][0]["plant"], plant_ref);
  const json next_result = full_result(server, next);
  EXPECT_EQ(next_result["learn_from"]["update_model"], false);
  EXPECT_THAT(next_result["axes"][0]["learning"].value("message", ""), HasSubstr("acceleration"));
}

}  // namespace
}  // namespace quell::testing
