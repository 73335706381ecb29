// `quell identify` as a user runs it: spawned as a process, exit codes and output checked.
#include <unistd.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "run_program.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;
using ::testing::StartsWith;

using Outcome = quell::testing::ProgramRun;

std::string slurp(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// One mode at 20 Hz, zeta 0.1, unity DC gain, sampled at 200 log-spaced points over 1..200 Hz.
json frf_model(int modes = 1) {
  const double w = 2 * std::numbers::pi * 20;
  json model = {{"type", "frf"}, {"modes", modes}};
  for (int i = 0; i < 200; ++i) {
    const double f = std::pow(200.0, i / 199.0);
    const std::complex<double> s(0, 2 * std::numbers::pi * f);
    const std::complex<double> g = w * w / (s * s + 2 * 0.1 * w * s + w * w);
    model["frequency_hz"].push_back(f);
    model["real"].push_back(g.real());
    model["imag"].push_back(g.imag());
  }
  return model;
}

class IdentifyCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("quell_identify_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  Outcome quell(const std::vector<std::string>& args) {
    return quell::testing::run_program(QUELL_CLI_PATH, args);
  }

  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return (dir_ / name).string();
  }

  fs::path dir_;
};

TEST_F(IdentifyCli, FrfPlantPrintsTheFittedModalPlantWithItsFit) {
  const json plant = {{"name", "stage-x"}, {"model", frf_model()}};
  const Outcome run = quell({"identify", write("plant.json", plant.dump())});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;
  const json printed = json::parse(run.out);
  EXPECT_EQ(printed["name"], "stage-x");
  EXPECT_EQ(printed["model"]["type"], "modal");
  ASSERT_EQ(printed["model"]["modes"].size(), 1u);
  EXPECT_NEAR(printed["model"]["modes"][0]["frequency_hz"].get<double>(), 20.0, 1e-8);
  EXPECT_NEAR(printed["model"]["modes"][0]["damping_ratio"].get<double>(), 0.1, 1e-9);
  for (const char* key : {"relative_rms_error", "band_hz", "points", "per_mode", "dc_gain"}) {
    EXPECT_TRUE(printed["fit"].contains(key)) << key;
  }
  EXPECT_LE(printed["fit"]["relative_rms_error"].get<double>(), 1e-9);
  EXPECT_FALSE(printed.contains("measurement"));
}

TEST_F(IdentifyCli, OutputDrivesACompensationJob) {
  const Outcome identified =
      quell({"identify", write("plant.json", json{{"model", frf_model()}}.dump()), "--measurement",
             "-o", (dir_ / "fitted.json").string()});
  ASSERT_EQ(identified.exit_code, 0) << identified.err;
  const json fitted = json::parse(slurp(dir_ / "fitted.json"));
  EXPECT_EQ(fitted["measurement"]["frequency_hz"].size(), 200u);
  json job = json::parse(slurp(fs::path(QUELL_SERVER_TEST_DATA_DIR) / "tiny_valid_job.json"));
  job["axes"][0]["plant"] = fitted;  // "fit" and "measurement" ride along
  const Outcome compensated = quell({"compensate", write("job.json", job.dump())});
  EXPECT_EQ(compensated.exit_code, 0) << compensated.err;
}

TEST_F(IdentifyCli, BareModelAndPrettyOutput) {
  const Outcome run = quell({"identify", write("model.json", frf_model().dump()), "--pretty"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("\n  \"fit\": {"));
  EXPECT_FALSE(json::parse(run.out).contains("name"));
}

TEST_F(IdentifyCli, InvalidFrfExitsTwoNamingTheField) {
  json model = frf_model();
  model["frequency_hz"][5] = 0.5;
  const Outcome run = quell({"identify", write("plant.json", json{{"model", model}}.dump())});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, StartsWith("error: model.frequency_hz[5]: must be greater than"));
  EXPECT_TRUE(run.out.empty());
}

// An FRF matrix (tests/reference/mimo_frf_reference.py: the H-frame's, exact) gives the coupled
// group's mimo_modal plant, which a coupled job then uses as printed.
TEST_F(IdentifyCli, FrfMatrixGivesAMimoModalPlantForACoupledJob) {
  const fs::path data(QUELL_TEST_DATA_DIR);
  const json ref = json::parse(slurp(data.parent_path() / "reference" / "mimo_frf_reference.json"));
  const json plant = {{"name", "hframe"}, {"model", ref.at("exact")}};
  const Outcome run = quell({"identify", write("frf.json", plant.dump())});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json printed = json::parse(run.out);
  EXPECT_EQ(printed["name"], "hframe");
  EXPECT_EQ(printed["model"]["type"], "mimo_modal");
  ASSERT_EQ(printed["model"]["modes"].size(), 3u);
  EXPECT_NEAR(printed["model"]["modes"][2]["frequency_hz"].get<double>(), 48.0, 48e-6);
  EXPECT_EQ(printed["fit"]["per_channel"].size(), 4u);
  EXPECT_LT(printed["fit"]["relative_rms_error"].get<double>(), 1e-6);
  json job = json::parse(slurp(data / "coupled" / "hframe_job.json"));
  job["coupled"][0]["plant"] = printed;  // "fit" rides along
  const Outcome compensated = quell({"compensate", write("job.json", job.dump()), "--summary"});
  EXPECT_EQ(compensated.exit_code, 0) << compensated.err;

  json square = ref.at("exact");
  square["real"][1].erase(1);
  square["imag"][1].erase(1);
  const Outcome refused = quell({"identify", write("bad.json", json{{"model", square}}.dump())});
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.err, StartsWith("error: model.real[1]: has 1 inputs, 2 outputs"));
}

TEST_F(IdentifyCli, ModalPlantIsNotAMeasurement) {
  const json plant = {{"model", {{"type", "modal"}, {"modes", json::array()}}}};
  const Outcome run = quell({"identify", write("plant.json", plant.dump())});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, StartsWith("error: model.type: quell identify needs a measured model"));
}

TEST_F(IdentifyCli, CsvNeedsModesAndIsFitted) {
  const json model = frf_model();
  std::string text = "Frequency (Hz),Real,Imag\n";
  for (std::size_t k = 0; k < model["frequency_hz"].size(); ++k) {
    text += model["frequency_hz"][k].dump() + "," + model["real"][k].dump() + "," +
            model["imag"][k].dump() + "\n";
  }
  const std::string csv = write("stage-y.csv", text);
  const Outcome without = quell({"identify", csv});
  EXPECT_EQ(without.exit_code, 2);
  EXPECT_THAT(without.err, HasSubstr("CSV input needs --modes N"));
  const Outcome run = quell({"identify", csv, "--modes", "1", "--band-hz", "2,150"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json printed = json::parse(run.out);
  EXPECT_EQ(printed["name"], "stage-y");
  EXPECT_GE(printed["fit"]["band_hz"][0].get<double>(), 2.0);
  EXPECT_NEAR(printed["model"]["modes"][0]["frequency_hz"].get<double>(), 20.0, 1e-8);
  const Outcome bad = quell({"identify", write("bad.csv", "1,2,3\n2,x,3\n"), "--modes", "1"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err, "error: line 2: column 2: expected a number, got 'x'\n");
}

TEST_F(IdentifyCli, HelpUsageErrorsAndMissingFile) {
  const Outcome help = quell({"identify", "--help"});
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_THAT(help.out, StartsWith("Usage: quell identify"));
  EXPECT_EQ(quell({"identify"}).exit_code, 2);
  const Outcome unknown = quell({"identify", "x.json", "--fast"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, HasSubstr("unknown option '--fast'"));
  const Outcome missing = quell({"identify", (dir_ / "none.json").string()});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, HasSubstr("none.json: cannot open"));
  const Outcome malformed = quell({"identify", write("bad.json", "{\"model\": ")});
  EXPECT_EQ(malformed.exit_code, 2);
  EXPECT_THAT(malformed.err, StartsWith("error: invalid JSON"));
}

}  // namespace
