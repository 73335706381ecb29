// The max-error objective and travel limits (issue 21, claims 9 and 4) through the real server:
// the C2 fields reach the solver, the result matches the independent LP of
// tests/reference/norm_reference.py, and refusals name the field or the sample.
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

json read_file_json(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  return json::parse(in);
}

/// Posts `job`, waits for it to end with `status`, and returns its C3 result (and, into `view`,
/// the job's last status view).
json run_to_result(const ServerProcess& server, const json& job, const std::string& status,
                   json* view = nullptr) {
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = json::parse(accepted.body).value("id", "");
  const json last = server.wait_for_job(id);
  EXPECT_EQ(last.value("status", ""), status);
  if (view) *view = last;
  return json::parse(server.get("/api/v1/jobs/" + id + "/result").body);
}

class ObjectiveApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
};

TEST_F(ObjectiveApiTest, SeedJobWithNormInfMatchesLinprog) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  json job = read_file_json(std::string(QUELL_TEST_DATA_DIR) + "/seed_butterfly_job.json");
  const json ref = read_file_json(std::string(QUELL_TEST_DATA_DIR) +
                                  "/../reference/norm_reference.json")["seed_butterfly"];
  job["objective"] = {{"norm", "inf"}};
  const json result = run_to_result(server, job, "succeeded");
  for (std::size_t a = 0; a < 2; ++a) {
    const double lp = ref["axes"][a]["max_error"];
    EXPECT_NEAR(result["axes"][a]["metrics"]["max_error"].get<double>(), lp, 1e-6 * lp);
  }
}

TEST_F(ObjectiveApiTest, TravelBelowTheStartFailsInfeasibleNamingTheSample) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  json job = tiny_job();
  const double start = job["axes"][0]["desired"][0];
  job["limits"] = {{"command", {{"position", {{"max", start - 0.5}}}}}};
  const json result = run_to_result(server, job, "failed");
  EXPECT_EQ(result["solver"]["status"], "infeasible");
  EXPECT_THAT(result["solver"].value("message", ""), HasSubstr("limits.command.position.max"));
  EXPECT_THAT(result["solver"].value("message", ""), HasSubstr("(sample "));
}

TEST_F(ObjectiveApiTest, TravelLimitHoldsOnTheCommand) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  json job = tiny_job();
  const json unconstrained = run_to_result(server, job, "succeeded");
  double top = -1e300, bottom = 1e300;
  for (const json& v : unconstrained["axes"][0]["command"]) {
    top = std::max(top, v.get<double>());
    bottom = std::min(bottom, v.get<double>());
  }
  const double max = top - 0.02 * (top - bottom);  // the free command leaves this travel
  job["limits"] = {{"command", {{"position", json::array({{{"max", max}}})}}}};
  job["objective"] = {{"norm", "inf"}};
  json view;
  const json result = run_to_result(server, job, "succeeded", &view);
  for (const json& v : result["axes"][0]["command"]) EXPECT_LE(v.get<double>(), max + 1e-9);
  // The job's view carries the travel beside the kinematic limits (for the dashboard).
  EXPECT_EQ(view["limits"]["command"]["position"][0]["max"].get<double>(), max);
  EXPECT_TRUE(view["limits"]["command"]["position"][0]["min"].is_null());
}

TEST_F(ObjectiveApiTest, NormInfWithLimitedLookaheadIsRefusedWithTheField) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  json job = tiny_job();
  job["objective"] = {{"norm", "inf"}};
  job["lookahead"] = {{"mode", "limited"}, {"window_samples", 100}, {"commit_samples", 20}};
  const auto refused = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(refused.status, 400);
  const json body = json::parse(refused.body);
  EXPECT_EQ(body["error"]["field"], "objective.norm");
  EXPECT_THAT(body["error"].value("message", ""), HasSubstr("needs full look-ahead"));
}

}  // namespace
}  // namespace quell::testing
