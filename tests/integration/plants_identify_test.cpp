// POST /plants with measured plants (issue 7) against the real server: the service fits the
// measurement, stores the fitted modal model with the measurement and the fit quality, plots
// both, keeps them across a restart, and refuses bad data by field.
//
// The measurements are synthesized here from the patent's Table 1 plants
// (tests/integration/data/seed_table1_plants.json, US 10,585,414 B2) by Eq. 1,
// G(s) = sum_i (alpha_i + beta_i s) / (s^2 + 2 zeta_i w_i s + w_i^2), s = j 2 pi f. Without
// noise the fit must give the Table 1 modes back.
#include <cmath>
#include <complex>
#include <csignal>
#include <cstdint>
#include <numbers>
#include <sstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "json_schema.hpp"
#include "server_process.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using Complex = std::complex<double>;

constexpr double kPi = std::numbers::pi;

json body_of(const client::Response& response) {
  return json::parse(response.body);
}

json table1_modes(int axis) {
  return json::parse(
      read_text(kIntegrationData / "seed_table1_plants.json"))["plants"][axis]["model"]["modes"];
}

// Eq. 1 at f (Hz).
Complex eq1(const json& modes, double f) {
  const Complex s(0, 2 * kPi * f);
  Complex g = 0;
  for (const json& mode : modes) {
    const double w = 2 * kPi * mode["frequency_hz"].get<double>();
    const double zeta = mode["damping_ratio"].get<double>();
    g += (mode["alpha"].get<double>() + mode["beta"].get<double>() * s) /
         (s * s + 2 * zeta * w * s + w * w);
  }
  return g;
}

std::vector<double> log_spaced(double lo, double hi, std::size_t n) {
  std::vector<double> f(n);
  for (std::size_t k = 0; k < n; ++k) {
    f[k] = lo * std::pow(hi / lo, static_cast<double>(k) / static_cast<double>(n - 1));
  }
  return f;
}

// A C1 plant of type "frf": Eq. 1 of `modes` at 400 log-spaced points over 1..200 Hz.
json frf_plant(const std::string& name, const json& modes, int fit_modes) {
  const std::vector<double> f = log_spaced(1, 200, 400);
  json real = json::array(), imag = json::array();
  for (const double fk : f) {
    const Complex g = eq1(modes, fk);
    real.push_back(g.real());
    imag.push_back(g.imag());
  }
  return {{"name", name},
          {"model",
           {{"type", "frf"},
            {"frequency_hz", f},
            {"real", real},
            {"imag", imag},
            {"modes", fit_modes}}}};
}

// Each fitted mode against Table 1 (both sorted by frequency).
void expect_modes_near(const json& fitted, const json& truth, const std::string& what) {
  ASSERT_EQ(fitted.size(), truth.size()) << what;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double f = truth[i]["frequency_hz"].get<double>();
    const double zeta = truth[i]["damping_ratio"].get<double>();
    const double alpha = truth[i]["alpha"].get<double>();
    EXPECT_NEAR(fitted[i]["frequency_hz"].get<double>(), f, 1e-4 * f) << what << " mode " << i;
    EXPECT_NEAR(fitted[i]["damping_ratio"].get<double>(), zeta, 1e-3 * zeta)
        << what << " mode " << i;
    EXPECT_NEAR(fitted[i]["alpha"].get<double>(), alpha, 1e-3 * std::abs(alpha))
        << what << " mode " << i;
  }
}

std::size_t stored_plant_files(const fs::path& data) {
  std::size_t count = 0;
  for (const auto& file : fs::directory_iterator(data / "plants")) {
    if (file.path().extension() == ".json") ++count;
  }
  return count;
}

class PlantsIdentifyTest : public ::testing::Test {
 protected:
  TempDir dir_;
  fs::path data() const { return dir_.path() / "data"; }
};

TEST_F(PlantsIdentifyTest, FrfIsFittedStoredPlottedAndKeptAcrossRestart) {
  const json truth = table1_modes(0);  // X: closely spaced modes at 42.53 and 42.60 Hz
  const json posted = frf_plant("frf-x", truth, 4);
  std::string id;
  json detail, response;
  {
    ServerProcess server(data());
    ASSERT_TRUE(server.started()) << server.banner();
    const auto created = server.post("/api/v1/plants", posted.dump());
    ASSERT_EQ(created.status, 201) << created.body;
    const json plant = body_of(created);
    id = plant["id"];
    EXPECT_EQ(plant["name"], "frf-x");
    EXPECT_EQ(plant["model"]["type"], "modal");
    expect_modes_near(plant["model"]["modes"], truth, "POST frf");
    ASSERT_TRUE(plant.contains("fit")) << plant.dump();
    EXPECT_LT(plant["fit"]["relative_rms_error"].get<double>(), 1e-4);  // noise-free
    EXPECT_EQ(plant["fit"]["points"], 400);
    EXPECT_EQ(plant["fit"]["source"], "frf");
    EXPECT_EQ(plant["fit"]["per_mode"].size(), 4u);
    EXPECT_FALSE(plant.contains("measurement"));  // the 201 stays small

    // The list carries the fit, not the measurement; GET of one carries both.
    const json listed = body_of(server.get("/api/v1/plants"))["plants"][0];
    EXPECT_EQ(listed["fit"], plant["fit"]);
    EXPECT_FALSE(listed.contains("measurement"));
    detail = body_of(server.get("/api/v1/plants/" + id));
    EXPECT_EQ(detail["model"], plant["model"]);
    // proto/schemas/plant.schema.json describes the request and both answers.
    const json schema = json::parse(read_text(kSchemaDir / "plant.schema.json"));
    for (const json& document : std::vector<json>{posted, plant, detail}) {
      EXPECT_THAT(validate_schema(schema, document), IsEmpty());
    }
    EXPECT_EQ(detail["measurement"]["frequency_hz"], posted["model"]["frequency_hz"]);
    EXPECT_EQ(detail["measurement"]["real"], posted["model"]["real"]);
    EXPECT_EQ(detail["measurement"]["imag"], posted["model"]["imag"]);

    const auto bode =
        server.get("/api/v1/plants/" + id + "/frequency_response?f_min=2&f_max=150&points=300");
    ASSERT_EQ(bode.status, 200) << bode.body;
    response = body_of(bode);
    // The model series as before (extended, not changed): the fitted model, which without
    // noise is Table 1's, so its magnitude equals Eq. 1 of the truth.
    ASSERT_EQ(response["frequency_hz"].size(), 300u);
    for (std::size_t i = 0; i < 300; i += 13) {
      const double f = response["frequency_hz"][i].get<double>();
      EXPECT_NEAR(response["magnitude_db"][i].get<double>(),
                  20 * std::log10(std::abs(eq1(truth, f))), 0.01)
          << f << " Hz";
    }
    // The measurement: the posted points inside [2, 150] Hz, exactly as posted.
    const json& measured = response["measurement"];
    std::size_t in_range = 0;
    for (const double f : posted["model"]["frequency_hz"]) in_range += f >= 2 && f <= 150;
    ASSERT_EQ(measured["frequency_hz"].size(), in_range);
    EXPECT_EQ(measured["points"], in_range);
    EXPECT_EQ(measured["decimated"], false);
    for (std::size_t i = 0; i < in_range; ++i) {
      const double f = measured["frequency_hz"][i].get<double>();
      EXPECT_GE(f, 2.0);
      EXPECT_LE(f, 150.0);
      const Complex g = eq1(truth, f);
      EXPECT_NEAR(measured["magnitude_db"][i].get<double>(), 20 * std::log10(std::abs(g)), 1e-9);
      // Phase on the model's branch: within a few degrees of the model curve near it.
      const double wrapped = measured["phase_deg"][i].get<double>() - std::arg(g) * 180 / kPi;
      EXPECT_NEAR(std::remainder(wrapped, 360.0), 0.0, 1e-9);
    }
    EXPECT_NEAR(measured["phase_deg"][0].get<double>(), response["phase_deg"][0].get<double>(),
                5.0);
    EXPECT_EQ(response["fit"], plant["fit"]);
    EXPECT_FALSE(measured.contains("coherence"));  // a measured FRF has none
    EXPECT_EQ(server.stop(SIGTERM), 0);
  }
  // After a restart: the same fit and measurement, not refitted, and the same plot.
  ServerProcess again(data());
  ASSERT_TRUE(again.started()) << again.banner();
  const auto reread = again.get("/api/v1/plants/" + id);
  ASSERT_EQ(reread.status, 200);
  EXPECT_EQ(body_of(reread), detail);
  EXPECT_EQ(body_of(again.get("/api/v1/plants/" + id +
                              "/frequency_response?f_min=2&f_max=150&points=300")),
            response);
  // And it is usable by id in a job (the fitted modal model).
  json job = tiny_job();
  job["axes"][0].erase("plant");
  job["axes"][0]["plant_id"] = id;
  const auto accepted = again.post("/api/v1/jobs", job.dump());
  ASSERT_EQ(accepted.status, 202) << accepted.body;
  EXPECT_EQ(again.wait_for_job(body_of(accepted)["id"])["status"], "succeeded");
}

TEST_F(PlantsIdentifyTest, CsvUploadWithMagnitudeAndPhaseIsFitted) {
  const json truth = table1_modes(1);  // Y
  std::ostringstream csv;
  csv.precision(17);
  csv << "frequency (Hz),magnitude (dB),phase (deg)\n";
  for (const double f : log_spaced(1, 200, 400)) {
    const Complex g = eq1(truth, f);
    csv << f << ',' << 20 * std::log10(std::abs(g)) << ',' << std::arg(g) * 180 / kPi << '\n';
  }
  ServerProcess server(data());
  ASSERT_TRUE(server.started()) << server.banner();
  const client::Headers csv_type = {{"Content-Type", "text/csv"}};
  const auto created =
      server.post("/api/v1/plants?name=csv-y&modes=4&band_hz=1,200", csv.str(), csv_type);
  ASSERT_EQ(created.status, 201) << created.body;
  const json plant = body_of(created);
  EXPECT_EQ(plant["name"], "csv-y");
  expect_modes_near(plant["model"]["modes"], truth, "CSV upload");
  EXPECT_EQ(plant["fit"]["band_hz"], json::array({1.0, 200.0}));

  // Media types other than JSON and CSV are still refused, and CSV only on /plants.
  EXPECT_EQ(
      server.post("/api/v1/plants?modes=4", csv.str(), {{"Content-Type", "text/plain"}}).status,
      415);
  EXPECT_EQ(server.post("/api/v1/jobs", csv.str(), csv_type).status, 415);
}

// A lightly damped mode simulated here (RK4, 20 steps per held input sample), excited by
// uniform noise from a fixed-seed LCG: io_data gives the H1 estimate with coherence.
TEST_F(PlantsIdentifyTest, IoDataStoresTheH1EstimateWithCoherence) {
  const double f0 = 25, zeta = 0.05, ts = 1e-3, w = 2 * kPi * f0;
  const std::size_t n = 8192;
  std::vector<double> input(n), output(n);
  std::uint64_t state = 12345;
  double x1 = 0, x2 = 0;  // x1'' + 2 zeta w x1' + w^2 x1 = u, y = w^2 x1 (unity DC gain)
  for (std::size_t k = 0; k < n; ++k) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
    input[k] = u;
    output[k] = w * w * x1;
    const double h = ts / 20;
    for (int step = 0; step < 20; ++step) {
      const auto f = [&](double a, double b) {
        return std::pair{b, u - 2 * zeta * w * b - w * w * a};
      };
      const auto [k1a, k1b] = f(x1, x2);
      const auto [k2a, k2b] = f(x1 + h / 2 * k1a, x2 + h / 2 * k1b);
      const auto [k3a, k3b] = f(x1 + h / 2 * k2a, x2 + h / 2 * k2b);
      const auto [k4a, k4b] = f(x1 + h * k3a, x2 + h * k3b);
      x1 += h / 6 * (k1a + 2 * k2a + 2 * k3a + k4a);
      x2 += h / 6 * (k1b + 2 * k2b + 2 * k3b + k4b);
    }
  }
  const json posted = {{"name", "io"},
                       {"model",
                        {{"type", "io_data"},
                         {"sample_time_s", ts},
                         {"input", input},
                         {"output", output},
                         {"modes", 1}}}};
  ServerProcess server(data());
  ASSERT_TRUE(server.started()) << server.banner();
  const auto created = server.post("/api/v1/plants", posted.dump());
  ASSERT_EQ(created.status, 201) << created.body;
  const json plant = body_of(created);
  ASSERT_EQ(plant["model"]["modes"].size(), 1u);
  EXPECT_NEAR(plant["model"]["modes"][0]["frequency_hz"].get<double>(), f0, 0.01 * f0);
  EXPECT_NEAR(plant["model"]["modes"][0]["damping_ratio"].get<double>(), zeta, 0.1 * zeta);
  EXPECT_EQ(plant["fit"]["source"], "io_data");
  EXPECT_GT(plant["fit"]["coherence"]["mean"].get<double>(), 0.95);

  const json response = body_of(server.get("/api/v1/plants/" + plant["id"].get<std::string>() +
                                           "/frequency_response?f_min=1&f_max=500&points=200"));
  const json& measured = response["measurement"];
  ASSERT_TRUE(measured.contains("coherence")) << measured.dump().substr(0, 300);
  const std::size_t points = measured["frequency_hz"].size();
  EXPECT_GT(points, 100u);  // 1024 bins of 0.49 Hz up to Nyquist
  ASSERT_EQ(measured["coherence"].size(), points);
  double mean = 0;
  for (const json& c : measured["coherence"]) {
    EXPECT_GE(c.get<double>(), 0.0);
    EXPECT_LE(c.get<double>(), 1.0 + 1e-12);
    mean += c.get<double>() / static_cast<double>(points);
  }
  EXPECT_GT(mean, 0.95);
  EXPECT_EQ(measured["sample_time_s"], ts);
}

TEST_F(PlantsIdentifyTest, BadMeasurementsAreRefusedByFieldAndNothingStoredIsLost) {
  ServerProcess server(data());
  ASSERT_TRUE(server.started()) << server.banner();
  const json good = frf_plant("kept", table1_modes(1), 4);
  const auto kept = server.post("/api/v1/plants", good.dump());
  ASSERT_EQ(kept.status, 201) << kept.body;
  const json before = body_of(server.get("/api/v1/plants"));

  const auto expect_refused = [&](const client::Response& response, const std::string& field,
                                  const std::string& fragment) {
    EXPECT_EQ(response.status, 400) << field << ": " << response.body;
    const json error = body_of(response)["error"];
    EXPECT_EQ(error["code"], "invalid_field") << response.body;
    EXPECT_EQ(error["field"], field) << response.body;
    EXPECT_THAT(error["message"].get<std::string>(), HasSubstr(fragment)) << response.body;
  };
  const auto post = [&](const json& plant) { return server.post("/api/v1/plants", plant.dump()); };
  json bad = good;
  std::swap(bad["model"]["frequency_hz"][10], bad["model"]["frequency_hz"][11]);
  expect_refused(post(bad), "model.frequency_hz[11]", "greater than frequency_hz[10]");
  bad = good;
  bad["model"]["frequency_hz"][0] = -1.0;
  expect_refused(post(bad), "model.frequency_hz[0]", "> 0");
  bad = good;
  bad["model"]["real"][3] = nullptr;  // what JSON.stringify makes of NaN
  expect_refused(post(bad), "model.real[3]", "number");
  bad = good;
  bad["model"]["band_hz"] = {19.0, 19.5};  // 2 points for 4 modes
  expect_refused(post(bad), "model.modes", "at least 9 measured points");
  bad = good;
  bad["model"]["band_hz"] = {300.0, 400.0};
  expect_refused(post(bad), "model.band_hz", "no measured point");
  bad = good;
  bad["model"]["imag"].erase(0);
  expect_refused(post(bad), "model.imag", "entries");
  bad = good;
  bad["model"].erase("modes");
  expect_refused(post(bad), "model.modes", "missing");
  // The fit runs on a handler thread, so its size is bounded (ServiceLimits::max_fit_*):
  // 400 points x 50^2 = 1e6 is allowed, 1200 x 50^2 is not; 20,001 points never are.
  const auto measurement_of = [](std::size_t n, int fit_modes) {
    json frf = {{"type", "frf"}, {"modes", fit_modes}};
    for (std::size_t k = 0; k < n; ++k) {
      frf["frequency_hz"].push_back(1.0 + static_cast<double>(k) * 0.01);
      frf["real"].push_back(1.0);
      frf["imag"].push_back(0.0);
    }
    return json{{"model", frf}};
  };
  expect_refused(post(measurement_of(1200, 50)), "model.modes", "points x modes^2");
  expect_refused(post(measurement_of(20'001, 1)), "model.frequency_hz",
                 "more than this service's 20000");

  const client::Headers csv_type = {{"Content-Type", "text/csv"}};
  expect_refused(server.post("/api/v1/plants?modes=1", "f,re,im\n1,1,0\n3,1,0\n2,1,0\n", csv_type),
                 "line 4", "increase strictly");
  expect_refused(
      server.post("/api/v1/plants?modes=1", "f,re,im\n1,1,0\n2,nan,0\n3,1,0\n", csv_type), "line 3",
      "expected a number");
  expect_refused(server.post("/api/v1/plants", "f,re,im\n1,1,0\n2,1,0\n3,1,0\n", csv_type), "modes",
                 "missing");
  expect_refused(server.post("/api/v1/plants?modes=2", "f,re,im\n1,1,0\n2,1,0\n3,1,0\n", csv_type),
                 "modes", "at least 5 measured points");
  expect_refused(server.post("/api/v1/plants?modes=1&band_hz=500,600",
                             "f,re,im\n1,1,0\n2,1,0\n3,1,0\n", csv_type),
                 "band_hz", "no measured point");
  expect_refused(
      server.post("/api/v1/plants?modes=1&band_hz=abc", "f,re,im\n1,1,0\n2,1,0\n3,1,0\n", csv_type),
      "band_hz", "LOW,HIGH");

  EXPECT_EQ(body_of(server.get("/api/v1/plants")), before);
  EXPECT_EQ(stored_plant_files(data()), 1u);
}

}  // namespace
}  // namespace quell::testing
