// Every class of refused request: status, error shape {"error": {code, field, message}}, and
// that nothing is stored because of it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

// Checks the C5 error shape and returns the error object.
json error_of(const client::Response& response) {
  const json body = json::parse(response.body);
  EXPECT_TRUE(body.contains("error")) << response.body;
  const json& error = body["error"];
  EXPECT_TRUE(error["code"].is_string()) << response.body;
  EXPECT_TRUE(error["field"].is_string()) << response.body;
  EXPECT_TRUE(error["message"].is_string()) << response.body;
  return error;
}

class ErrorsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(
        data_dir(), std::vector<std::string>{"--max-samples", "500", "--max-body-bytes", "65536",
                                             "--workers", "0"});
    ASSERT_TRUE(server_->started()) << server_->banner();
  }
  // Nothing refused may leave a trace: no job known, no job file written.
  void TearDown() override {
    if (!server_ || !server_->started()) return;
    EXPECT_EQ(json::parse(server_->get("/api/v1/jobs").body)["jobs"].size(), 0u);
    EXPECT_TRUE(fs::is_empty(data_dir() / "jobs"));
    EXPECT_TRUE(fs::is_empty(data_dir() / "plants"));
  }
  fs::path data_dir() const { return dir_.path() / "data"; }

  json post_job_error(const std::string& body, int status = 400) {
    const auto response = server_->post("/api/v1/jobs", body);
    EXPECT_EQ(response.status, status) << response.body;
    return error_of(response);
  }

  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(ErrorsTest, MalformedJson) {
  const json error = post_job_error("{\"sample_time_s\": 0.001,");
  EXPECT_EQ(error["code"], "invalid_json");
  EXPECT_THAT(error["message"].get<std::string>(), HasSubstr("line 1"));
}

TEST_F(ErrorsTest, NanLiteralIsNotJson) {
  json job = tiny_job();
  std::string text = job.dump();
  text.replace(text.find("\"desired\":[0.0"), 14, "\"desired\":[NaN");
  EXPECT_EQ(post_job_error(text)["code"], "invalid_json");
}

TEST_F(ErrorsTest, WrongTypeNamesTheElement) {
  const json error = post_job_error(read_text(kServerData / "invalid_desired_string.json"));
  EXPECT_EQ(error["code"], "invalid_field");
  EXPECT_EQ(error["field"], "axes[0].desired[17]");
  EXPECT_THAT(error["message"].get<std::string>(), HasSubstr("expected a number"));
}

TEST_F(ErrorsTest, EmptyDesired) {
  json job = tiny_job();
  job["axes"][0]["desired"] = json::array();
  EXPECT_EQ(post_job_error(job.dump())["field"], "axes[0].desired");
}

TEST_F(ErrorsTest, MismatchedAxisLengths) {
  json job = tiny_job();
  json y = job["axes"][0];
  y["name"] = "y";
  y["desired"].erase(y["desired"].size() - 1);
  job["axes"].push_back(y);
  const json error = post_job_error(job.dump());
  EXPECT_THAT(error["field"].get<std::string>(), HasSubstr("axes[1]"));
}

TEST_F(ErrorsTest, UnknownPlantId) {
  json job = tiny_job();
  job["axes"][0].erase("plant");
  job["axes"][0]["plant_id"] = "no-such-plant";
  const json error = post_job_error(job.dump());
  EXPECT_EQ(error["code"], "unknown_plant");
  EXPECT_EQ(error["field"], "axes[0].plant_id");
}

TEST_F(ErrorsTest, TooManySamples) {
  json job = tiny_job();
  for (int i = 0; i < 400; ++i) job["axes"][0]["desired"].push_back(1.0);  // 601 > 500
  const json error = post_job_error(job.dump());
  EXPECT_EQ(error["code"], "too_many_samples");
  EXPECT_EQ(error["field"], "axes[0].desired");
}

// The outside probe's job: 201 samples with settle_s 9999 expanded to 10^7 samples, past
// --max-samples, and ran (and re-ran after every restart). The hold counts against the budget.
TEST_F(ErrorsTest, SettleHoldCountsAgainstTheSampleBudget) {
  json job = tiny_job();
  job["settle_s"] = 9999;
  const json error = post_job_error(job.dump());
  EXPECT_EQ(error["code"], "too_many_samples");
  EXPECT_EQ(error["field"], "settle_s");
  EXPECT_THAT(error["message"].get<std::string>(), HasSubstr("at most 500"));
  // Counted exactly: tiny_job has 201 samples at 1 ms, a 0.3 s hold adds 300: 501 > 500.
  job["settle_s"] = 0.3;
  const json over_by_one = post_job_error(job.dump());
  EXPECT_EQ(over_by_one["field"], "settle_s");
  EXPECT_THAT(over_by_one["message"].get<std::string>(), HasSubstr("201 + 300 samples"));
}

TEST_F(ErrorsTest, OutOfRangeSetting) {
  json job = tiny_job();
  job["spline"]["degree"] = 42;
  EXPECT_EQ(post_job_error(job.dump())["field"], "spline.degree");
}

TEST_F(ErrorsTest, OversizeBodyIs413) {
  const std::string big = "[" + std::string(70000, ' ') + "]";
  const auto response = server_->post("/api/v1/jobs", big);
  EXPECT_EQ(response.status, 413);
  EXPECT_EQ(error_of(response)["code"], "too_large");
  // A Content-Length above the limit is refused before the body is read.
  client::Connection connection("127.0.0.1", server_->port());
  connection.send_raw(
      "POST /api/v1/jobs HTTP/1.1\r\nHost: q\r\nContent-Type: application/json\r\n"
      "Content-Length: 900000000\r\n\r\n");
  EXPECT_EQ(connection.read_response().status, 413);
}

TEST_F(ErrorsTest, WrongContentTypeIs415) {
  const auto response =
      server_->post("/api/v1/jobs", tiny_job().dump(), {{"Content-Type", "text/plain"}});
  EXPECT_EQ(response.status, 415);
  EXPECT_EQ(error_of(response)["code"], "unsupported_media_type");
  EXPECT_EQ(server_->post("/api/v1/plants", "{}", {{"Content-Type", "application/xml"}}).status,
            415);
  // Parameters and case do not matter.
  EXPECT_EQ(
      server_->post("/api/v1/plants", "{}", {{"Content-Type", "Application/JSON; charset=utf-8"}})
          .status,
      400);
}

TEST_F(ErrorsTest, UnknownRouteIs404) {
  for (const char* path : {"/api/v1/nope", "/api/v2/jobs", "/api/v1/jobs/x/y/z/w",
                           "/api/v1/jobs/0123456789abcdef", "/api/v1/jobs/..%2f..%2fetc"}) {
    const auto response = server_->get(path);
    EXPECT_EQ(response.status, 404) << path;
    error_of(response);
  }
  const auto series = server_->get("/api/v1/plants/nope/frequency_response");
  EXPECT_EQ(series.status, 404);
}

TEST_F(ErrorsTest, WrongMethodIs405WithAllow) {
  const auto response = server_->request("PUT", "/api/v1/jobs", "{}");
  EXPECT_EQ(response.status, 405);
  EXPECT_EQ(response.header("allow").value_or(""), "GET, HEAD, POST");
  EXPECT_EQ(error_of(response)["code"], "method_not_allowed");
  EXPECT_EQ(server_->request("POST", "/api/v1/health", "{}").status, 405);
  EXPECT_EQ(server_->request("DELETE", "/api/v1/plants").status, 405);
}

TEST_F(ErrorsTest, InvalidPlantNamesTheField) {
  const auto response =
      server_->post("/api/v1/plants",
                    R"({"name": "p", "model": {"type": "modal", "modes": [{"frequency_hz": 10,
          "damping_ratio": -1, "alpha": 1, "beta": 0}]}})");
  EXPECT_EQ(response.status, 400);
  EXPECT_EQ(error_of(response)["field"], "model.modes[0].damping_ratio");
}

TEST_F(ErrorsTest, BadQueryParameter) {
  for (const char* target : {"/api/v1/jobs?limit=abc", "/api/v1/jobs?limit=0"}) {
    const auto response = server_->get(target);
    EXPECT_EQ(response.status, 400) << target;
    EXPECT_EQ(error_of(response)["field"], "limit");
  }
}

TEST_F(ErrorsTest, MalformedHttpIs400) {
  client::Connection connection("127.0.0.1", server_->port());
  connection.send_raw("THIS IS NOT HTTP\r\n\r\n");
  EXPECT_EQ(connection.read_response().status, 400);
}

}  // namespace
}  // namespace quell::testing
