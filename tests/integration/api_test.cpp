// Every route of C5 against the real server, happy paths.
#include <algorithm>
#include <csignal>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::EndsWith;
using ::testing::StartsWith;

json body_of(const client::Response& response) {
  return json::parse(response.body);
}

// The tiny job with a second axis (y = 0.5 x) so that contour series exist.
json two_axis_job() {
  json job = tiny_job();
  json y = job["axes"][0];
  y["name"] = "y";
  for (json& value : y["desired"]) value = value.get<double>() * 0.5;
  job["axes"].push_back(y);
  return job;
}

std::string run_job(const ServerProcess& server, const json& job) {
  const auto accepted = server.post("/api/v1/jobs", job.dump());
  EXPECT_EQ(accepted.status, 202) << accepted.body;
  const std::string id = body_of(accepted).value("id", "");
  EXPECT_EQ(server.wait_for_job(id).value("status", ""), "succeeded");
  return id;
}

class ApiTest : public ::testing::Test {
 protected:
  TempDir dir_;
};

TEST_F(ApiTest, HealthAtBothPaths) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started()) << server.banner();
  for (const char* path : {"/health", "/api/v1/health"}) {
    const auto response = server.get(path);
    EXPECT_EQ(response.status, 200) << path;
    EXPECT_EQ(body_of(response)["status"], "ok");
    EXPECT_THAT(response.header("content-type").value_or(""), HasSubstr("application/json"));
    // Which replica answered (default hostname-pid) and the store it uses.
    EXPECT_THAT(body_of(response)["replica"].get<std::string>(),
                EndsWith(std::to_string(server.pid())));
    EXPECT_EQ(body_of(response)["store"], json({{"backend", "files"}, {"reachable", true}}));
  }
}

TEST_F(ApiTest, PlantsCreateListReadFrequencyResponseDelete) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  const json plants = json::parse(read_text(kIntegrationData / "seed_table1_plants.json"));
  const auto created = server.post("/api/v1/plants", plants["plants"][0].dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string id = body_of(created)["id"];
  EXPECT_EQ(created.header("location").value_or(""), "/api/v1/plants/" + id);
  EXPECT_EQ(body_of(created)["name"], "seed-stage-x");

  const json list = body_of(server.get("/api/v1/plants"));
  ASSERT_EQ(list["plants"].size(), 1u);
  EXPECT_EQ(list["plants"][0]["id"], id);
  const json plant = body_of(server.get("/api/v1/plants/" + id));
  EXPECT_EQ(plant["model"]["type"], "modal");
  EXPECT_EQ(plant["model"]["modes"].size(), 4u);

  const auto bode =
      server.get("/api/v1/plants/" + id + "/frequency_response?f_min=1&f_max=200&points=300");
  ASSERT_EQ(bode.status, 200) << bode.body;
  const json fr = body_of(bode);
  ASSERT_EQ(fr["frequency_hz"].size(), 300u);
  ASSERT_EQ(fr["magnitude_db"].size(), 300u);
  ASSERT_EQ(fr["phase_deg"].size(), 300u);
  EXPECT_DOUBLE_EQ(fr["frequency_hz"][0].get<double>(), 1.0);
  EXPECT_NEAR(fr["frequency_hz"][299].get<double>(), 200.0, 1e-9);
  // Unwrapped: no jump of 180 degrees or more between neighbours.
  for (std::size_t i = 1; i < 300; ++i) {
    EXPECT_LT(std::abs(fr["phase_deg"][i].get<double>() - fr["phase_deg"][i - 1].get<double>()),
              180.0);
  }
  EXPECT_EQ(fr["poles"].size(), 8u);                    // four modes
  EXPECT_EQ(fr["non_minimum_phase_zeros"].size(), 1u);  // the seed's X axis has one
  EXPECT_NEAR(fr["dc_gain"].get<double>(), 1.0, 1e-3);
  EXPECT_NEAR(fr["magnitude_db"][0].get<double>(), 0.0, 0.1);  // unity gain at low frequency

  EXPECT_EQ(server.del("/api/v1/plants/" + id).status, 204);
  EXPECT_EQ(server.get("/api/v1/plants/" + id).status, 404);
  EXPECT_EQ(server.del("/api/v1/plants/" + id).status, 404);
}

TEST_F(ApiTest, JobRoundTripListResultAndCsv) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  const auto accepted = server.post("/api/v1/jobs", tiny_job().dump());
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  const json view = body_of(accepted);
  const std::string first = view["id"];
  EXPECT_THAT(view["status"].get<std::string>(), ::testing::AnyOf("queued", "running"));
  EXPECT_EQ(accepted.header("location").value_or(""), "/api/v1/jobs/" + first);
  const json done = server.wait_for_job(first);
  EXPECT_EQ(done["status"], "succeeded");
  EXPECT_DOUBLE_EQ(done["progress"].get<double>(), 1.0);
  EXPECT_EQ(done["solver"]["status"], "optimal");
  ASSERT_EQ(done["axes"].size(), 1u);
  EXPECT_LT(done["axes"][0]["rms_error"].get<double>(),
            done["axes"][0]["uncompensated_rms_error"].get<double>());

  std::this_thread::sleep_for(std::chrono::milliseconds(5));  // distinct created_at
  const std::string second = run_job(server, tiny_job());
  const json list = body_of(server.get("/api/v1/jobs"));
  ASSERT_EQ(list["jobs"].size(), 2u);
  EXPECT_EQ(list["jobs"][0]["id"], second);  // newest first
  EXPECT_EQ(list["jobs"][1]["id"], first);
  for (const json& job : list["jobs"]) {
    for (const char* key : {"id", "status", "progress", "created_at", "axes"}) {
      EXPECT_TRUE(job.contains(key)) << key;
    }
    EXPECT_EQ(job["axes"][0]["name"], "x");
    EXPECT_TRUE(job["axes"][0].contains("uncompensated_rms_error"));
  }
  EXPECT_EQ(body_of(server.get("/api/v1/jobs?limit=1"))["jobs"].size(), 1u);

  const auto result = server.get("/api/v1/jobs/" + first + "/result");
  ASSERT_EQ(result.status, 200);
  const json c3 = body_of(result);
  EXPECT_EQ(c3["job_id"], first);
  EXPECT_EQ(c3["status"], "succeeded");
  EXPECT_EQ(c3["axes"][0]["command"].size(), 201u);
  EXPECT_EQ(c3["axes"][0]["predicted_output"].size(), 201u);
  EXPECT_FALSE(c3["axes"][0].contains("desired"));  // plain C3 by default
  const json all = body_of(server.get("/api/v1/jobs/" + first + "/result?series=all"));
  EXPECT_EQ(all["axes"][0]["desired"].size(), 201u);
  EXPECT_EQ(all["axes"][0]["uncompensated_output"].size(), 201u);

  const auto csv = server.get("/api/v1/jobs/" + first + "/result", {{"Accept", "text/csv"}});
  ASSERT_EQ(csv.status, 200);
  EXPECT_THAT(csv.header("content-type").value_or(""), StartsWith("text/csv"));
  EXPECT_THAT(csv.body, StartsWith("t,x_desired,x_command,x_predicted\r\n"));
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 202);  // header + 201 rows
  // Row k: t = k Ts, then the desired sample as sent.
  const std::size_t row2 = csv.body.find("\r\n", csv.body.find("\r\n") + 2) + 2;
  EXPECT_THAT(csv.body.substr(row2), StartsWith("0.001,"));
}

TEST_F(ApiTest, JobWithStoredPlantId) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  json job = tiny_job();
  const auto created = server.post("/api/v1/plants", job["axes"][0]["plant"].dump());
  ASSERT_EQ(created.status, 201);
  job["axes"][0].erase("plant");
  job["axes"][0]["plant_id"] = body_of(created)["id"];
  run_job(server, job);
}

TEST_F(ApiTest, EveryPlotSeriesAndDecimationKeepsExtremes) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  const std::string id = run_job(server, two_axis_job());
  const std::string base = "/api/v1/jobs/" + id + "/plot/";
  for (const char* series : {"desired", "command", "predicted", "uncompensated", "error", "contour",
                             "velocity", "acceleration", "spectrum"}) {
    const auto response = server.get(base + series + "?max_points=40");
    ASSERT_EQ(response.status, 200) << series << ": " << response.body;
    const json plot = body_of(response);
    EXPECT_EQ(plot["series"], series);
    const std::string x = plot["x"];
    EXPECT_EQ(x, std::string(series) == "spectrum" ? "frequency_hz" : "t");
    EXPECT_LE(plot[x].size(), 40u);
    for (const json& axis : plot["axes"]) EXPECT_EQ(axis["values"].size(), plot[x].size());
    const auto svg = server.get(base + series + ".svg?max_points=40");
    ASSERT_EQ(svg.status, 200) << series;
    EXPECT_EQ(svg.header("content-type").value_or(""), "image/svg+xml");
    EXPECT_THAT(svg.body, StartsWith("<svg"));
    EXPECT_THAT(svg.body, HasSubstr("<polyline"));
  }
  const json spectrum = body_of(server.get(base + "spectrum"));
  EXPECT_TRUE(spectrum["axes"][0].contains("uncompensated"));
  EXPECT_EQ(body_of(server.get(base + "contour"))["axes"][0]["name"], "contour");

  // Decimated to 20 points, the extremes of every curve are those of the full series.
  const json full = body_of(server.get(base + "error?max_points=100000"));
  const json small = body_of(server.get(base + "error?max_points=20"));
  EXPECT_EQ(full["t"].size(), 201u);
  EXPECT_FALSE(full["decimated"].get<bool>());
  EXPECT_TRUE(small["decimated"].get<bool>());
  EXPECT_EQ(small["source_points"], 201);
  for (std::size_t a = 0; a < 2; ++a) {
    for (const char* curve : {"values", "uncompensated"}) {
      const auto f = full["axes"][a][curve].get<std::vector<double>>();
      const auto s = small["axes"][a][curve].get<std::vector<double>>();
      EXPECT_EQ(*std::max_element(f.begin(), f.end()), *std::max_element(s.begin(), s.end()));
      EXPECT_EQ(*std::min_element(f.begin(), f.end()), *std::min_element(s.begin(), s.end()));
    }
  }
}

TEST_F(ApiTest, CancelQueuedJobIsImmediate) {
  ServerProcess server(dir_.path() / "data", {"--workers", "0"});
  ASSERT_TRUE(server.started());
  const std::string id = body_of(server.post("/api/v1/jobs", tiny_job().dump()))["id"];
  EXPECT_EQ(body_of(server.get("/api/v1/jobs/" + id))["status"], "queued");
  const auto cancelled = server.del("/api/v1/jobs/" + id);
  ASSERT_EQ(cancelled.status, 200) << cancelled.body;
  EXPECT_EQ(body_of(cancelled)["status"], "cancelled");
  const auto result = server.get("/api/v1/jobs/" + id + "/result");
  EXPECT_EQ(result.status, 409);
  EXPECT_EQ(body_of(result)["error"]["code"], "no_result");
  // A second DELETE deletes the cancelled (finished) job.
  EXPECT_EQ(server.del("/api/v1/jobs/" + id).status, 204);
  EXPECT_EQ(server.get("/api/v1/jobs/" + id).status, 404);
  EXPECT_EQ(server.del("/api/v1/jobs/0000000000000000").status, 404);
}

TEST_F(ApiTest, MetricsInPrometheusText) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  run_job(server, tiny_job());
  server.get("/api/v1/nope");
  const auto metrics = server.get("/metrics");
  ASSERT_EQ(metrics.status, 200);
  EXPECT_THAT(metrics.header("content-type").value_or(""), StartsWith("text/plain; version=0.0.4"));
  EXPECT_THAT(metrics.body, HasSubstr("quell_http_requests_total{method=\"POST\",route=\"/api/"
                                      "v1/jobs\",status=\"202\"} 1"));
  EXPECT_THAT(
      metrics.body,
      HasSubstr("quell_http_requests_total{method=\"GET\",route=\"unknown\",status=\"404\"}"));
  EXPECT_THAT(metrics.body, HasSubstr("quell_job_queue_depth 0"));
  EXPECT_THAT(metrics.body, HasSubstr("quell_jobs{status=\"succeeded\"} 1"));
  EXPECT_THAT(metrics.body, HasSubstr("quell_solve_seconds_count 1"));
  EXPECT_THAT(metrics.body, HasSubstr("quell_solve_seconds_bucket{le=\"+Inf\"} 1"));
  EXPECT_EQ(server.get("/api/v1/metrics").status, 200);
}

TEST_F(ApiTest, OneJsonLogLinePerRequest) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  server.get("/api/v1/health");
  server.get("/api/v1/jobs/ffffffffffffffff");
  server.stop(SIGTERM);
  int requests = 0;
  std::istringstream lines(server.log());
  for (std::string line; std::getline(lines, line);) {
    const json entry = json::parse(line);  // every line is JSON
    EXPECT_TRUE(entry.contains("ts"));
    if (entry.value("event", "") != "request") continue;
    ++requests;
    for (const char* key : {"method", "target", "route", "status", "ms", "bytes", "remote"}) {
      EXPECT_TRUE(entry.contains(key)) << key << " in " << line;
    }
  }
  EXPECT_EQ(requests, 2);
}

TEST_F(ApiTest, KeepAliveAndPipelining) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  client::Connection connection("127.0.0.1", server.port());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(connection.request("GET", "/api/v1/health").status, 200);
  // Two requests in one write: the answers come back in order on the same connection.
  connection.send_raw(
      "GET /api/v1/jobs/0000000000000000 HTTP/1.1\r\nHost: q\r\n\r\n"
      "GET /api/v1/health HTTP/1.1\r\nHost: q\r\n\r\n");
  EXPECT_EQ(connection.read_response().status, 404);
  EXPECT_EQ(connection.read_response().status, 200);
}

TEST_F(ApiTest, StaticFilesWithContentTypes) {
  const fs::path web = dir_.path() / "web";
  fs::create_directories(web / "js");
  fs::create_directories(web / "css");
  fs::create_directories(web / "vendor");
  const std::map<std::string, std::string> files{{"index.html", "text/html; charset=utf-8"},
                                                 {"js/app.js", "text/javascript; charset=utf-8"},
                                                 {"css/style.css", "text/css; charset=utf-8"},
                                                 {"vendor/logo.svg", "image/svg+xml"},
                                                 {"screenshot.png", "image/png"}};
  for (const auto& [name, type] : files) std::ofstream(web / name) << "content of " << name;
  ServerProcess server(dir_.path() / "data", {"--web-root", web.string()});
  ASSERT_TRUE(server.started());
  for (const auto& [name, type] : files) {
    const auto response = server.get("/" + name);
    ASSERT_EQ(response.status, 200) << name;
    EXPECT_EQ(response.header("content-type").value_or(""), type) << name;
    EXPECT_EQ(response.body, "content of " + name);
  }
  EXPECT_EQ(server.get("/").body, "content of index.html");
  EXPECT_EQ(server.get("/missing.js").status, 404);
  EXPECT_EQ(server.post("/index.html", "{}").status, 405);
}

TEST_F(ApiTest, NoDashboardPageWithoutWebRoot) {
  ServerProcess server(dir_.path() / "data");
  ASSERT_TRUE(server.started());
  const auto page = server.get("/");
  EXPECT_EQ(page.status, 200);
  EXPECT_THAT(page.header("content-type").value_or(""), StartsWith("text/html"));
  EXPECT_THAT(page.body, HasSubstr("dashboard is not built"));
}

}  // namespace
}  // namespace quell::testing
