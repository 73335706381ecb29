#include "rest_series.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "quell/client/http_client.hpp"

namespace quell::examples {
namespace {

using nlohmann::json;

struct RestError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Api {
 public:
  Api(std::string host, std::uint16_t port, const std::string& token)
      : host_(std::move(host)), port_(port) {
    headers_.emplace_back("Content-Type", "application/json");
    if (!token.empty()) headers_.emplace_back("Authorization", "Bearer " + token);
  }

  json call(const std::string& method, const std::string& target, const json& body, int expected) {
    const client::Response r =
        client::request(host_, port_, method, target, body.is_null() ? "" : body.dump(), headers_);
    if (r.status != expected)
      throw RestError(method + " " + target + " answered " + std::to_string(r.status) + ": " +
                      r.body.substr(0, 400));
    return r.body.empty() ? json() : json::parse(r.body);
  }

 private:
  std::string host_;
  std::uint16_t port_;
  client::Headers headers_;
};

json wait_for_job(Api& api, const std::string& id, double wait_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  for (;;) {
    json status = api.call("GET", "/api/v1/jobs/" + id, nullptr, 200);
    const std::string s = status.value("status", "");
    if (s == "succeeded") return status;
    if (s == "failed" || s == "cancelled")
      throw RestError("job " + id + " " + s + ": " + status.dump().substr(0, 400));
    if (std::chrono::steady_clock::now() > deadline)
      throw RestError("job " + id + " did not finish within " + std::to_string(wait_s) + " s");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

double rms_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

}  // namespace

int run_rest_series(const RestSeriesOptions& o, std::ostream& log) {
  Api api(o.host, o.port, o.token);
  std::ifstream file(o.job);
  if (!file) {
    log << "quell-controller: cannot read " << o.job << "\n";
    return 1;
  }
  json body = json::parse(file);
  for (std::size_t a = 0; a < o.plant_ids.size() && a < body.at("axes").size(); ++a) {
    json& axis = body["axes"][a];
    axis.erase("plant");
    axis["plant_id"] = o.plant_ids[a];
  }
  json report = json::array();
  try {
    for (int run = 0; run <= o.runs; ++run) {
      const std::string id = api.call("POST", "/api/v1/jobs", body, 202).at("id");
      wait_for_job(api, id, o.wait_s);
      const json result =
          api.call("GET", "/api/v1/jobs/" + id + "/result?series=all", nullptr, 200);
      const double ts = result.at("sample_time_s");
      const json& axes = result.at("axes");
      // Every run starts at rest: a new machine per run, the noise seeded per run.
      SimulationOptions sim = o.simulation;
      sim.seed = o.simulation.seed + static_cast<std::uint64_t>(run);
      SimulatedMachine machine(o.true_plants, axes.size(), ts, sim);
      json measurement = {{"sample_time_s", ts}, {"job_id", id}, {"axes", json::array()}};
      if (o.send_delay) measurement["delay_samples"] = o.simulation.delay_samples;
      json line = {{"run", run}, {"job_id", id}, {"axes", json::array()}};
      log << "run " << run << " job " << id << ":";
      for (std::size_t a = 0; a < axes.size(); ++a) {
        const std::vector<double> command = axes[a].at("command");
        const std::vector<double> desired = axes[a].at("desired");
        machine.execute(a, command);
        measurement["axes"].push_back(
            {{"name", axes[a].at("name")}, {"output", machine.measured(a)}});
        const double true_rms = rms_difference(desired, machine.truth(a));
        line["axes"].push_back({{"name", axes[a].at("name")},
                                {"true_rms_error", true_rms},
                                {"predicted_rms_error", axes[a].at("metrics").at("rms_error")}});
        log << " " << axes[a].at("name").get<std::string>() << " " << true_rms * 1e3 << " um";
        if (axes[a].contains("learning"))
          log << " (gain " << axes[a].at("learning").value("gain", 0.0) << ")";
      }
      const json record =
          api.call("POST", "/api/v1/jobs/" + id + "/measurements", measurement, 201);
      line["measurement_id"] = record.at("id");
      line["delay"] = record.at("delay");
      for (std::size_t a = 0; a < record.at("axes").size(); ++a) {
        const json& update = record.at("axes")[a].at("model_update");
        line["axes"][a]["model_update"] = update.value("status", "");
        if (update.contains("version")) line["axes"][a]["plant_version"] = update.at("version");
      }
      log << "; measured, delay " << record.at("delay").value("samples", 0L) << "\n";
      report.push_back(line);
      body = {{"learn_from", {{"job_id", id}, {"measurement", record.at("id")}}}};
    }
  } catch (const std::exception& error) {
    log << "quell-controller: " << error.what() << "\n";
    return 1;
  }
  if (o.report_json) std::ofstream(*o.report_json) << report.dump(1) << "\n";
  return 0;
}

}  // namespace quell::examples
