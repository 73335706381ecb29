// The quell program as a user runs it: spawned as a process, exit codes and output checked.
#include <unistd.h>

#include <filesystem>
#include <fstream>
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

const fs::path kServerData = QUELL_SERVER_TEST_DATA_DIR;
const fs::path kSharedData = QUELL_TEST_DATA_DIR;

using ProcessOutput = quell::testing::ProgramRun;

std::string read_file(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// A fresh directory per test, removed afterwards.
class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("quell_cli_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Runs `quell args...` with standard input from `stdin_path` (or /dev/null).
  ProcessOutput quell(const std::vector<std::string>& args,
                      const fs::path& stdin_path = "/dev/null") {
    return quell::testing::run_program(QUELL_CLI_PATH, args, stdin_path.string());
  }

  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }

  fs::path dir_;
};

// The C3 fields every successful result must have.
void expect_c3_result(const json& result, std::size_t axes) {
  ASSERT_TRUE(result.is_object());
  for (const char* key : {"job_id", "status", "sample_time_s", "axes", "solver"}) {
    EXPECT_TRUE(result.contains(key)) << key;
  }
  EXPECT_EQ(result["status"], "succeeded");
  EXPECT_EQ(result["solver"]["status"], "optimal");
  ASSERT_EQ(result["axes"].size(), axes);
  for (const json& axis : result["axes"]) {
    for (const char* key : {"name", "command", "predicted_output", "control_points", "metrics"}) {
      EXPECT_TRUE(axis.contains(key)) << key;
    }
    for (const char* key : {"rms_error", "max_error", "uncompensated_rms_error",
                            "uncompensated_max_error", "command_peak"}) {
      EXPECT_TRUE(axis["metrics"].contains(key)) << key;
    }
  }
  EXPECT_EQ(result.contains("contour"), axes >= 2);
}

TEST_F(CliTest, HelpExitsZero) {
  const ProcessOutput run = quell({"--help"});
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_THAT(run.out, StartsWith("Usage: quell"));
  EXPECT_THAT(run.out, HasSubstr("compensate JOB.json"));
}

TEST_F(CliTest, VersionExitsZero) {
  const ProcessOutput run = quell({"--version"});
  EXPECT_EQ(run.exit_code, 0);
  EXPECT_THAT(run.out, StartsWith("quell "));
}

TEST_F(CliTest, NoCommandIsAUsageError) {
  const ProcessOutput run = quell({});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, StartsWith("error: no command given"));
}

TEST_F(CliTest, UnknownCommandIsAUsageError) {
  const ProcessOutput run = quell({"compensat", "job.json"});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("unknown command 'compensat'"));
}

TEST_F(CliTest, UnknownOptionIsAUsageError) {
  const ProcessOutput run =
      quell({"compensate", (kServerData / "tiny_valid_job.json").string(), "--fast"});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("unknown option '--fast'"));
}

// quell identify: identify_cli_test.cpp.

TEST_F(CliTest, InvalidJobExitsTwoNamingTheField) {
  const ProcessOutput run =
      quell({"compensate", (kServerData / "invalid_desired_string.json").string()});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_EQ(run.err, "error: axes[0].desired[17]: expected a number, got string\n");
  EXPECT_TRUE(run.out.empty());
}

TEST_F(CliTest, MissingJobFileExitsTwo) {
  const ProcessOutput run = quell({"compensate", (dir_ / "no-such-job.json").string()});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("no-such-job.json: cannot open (No such file or directory)"));
}

TEST_F(CliTest, MalformedJsonExitsTwo) {
  const ProcessOutput run =
      quell({"compensate", write("bad.json", "{\"sample_time_s\": 0.001,").string()});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, StartsWith("error: invalid JSON at line 1"));
}

TEST_F(CliTest, PlantIdIsUnknownWithoutAStore) {
  json job = json::parse(read_file(kServerData / "tiny_valid_job.json"));
  job["axes"][0].erase("plant");
  job["axes"][0]["plant_id"] = "stage-x";
  const ProcessOutput run = quell({"compensate", write("job.json", job.dump()).string()});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_EQ(run.err, "error: axes[0].plant_id: unknown plant id 'stage-x'\n");
}

TEST_F(CliTest, ValidJobPrintsTheC3Result) {
  const ProcessOutput run = quell({"compensate", (kServerData / "tiny_valid_job.json").string()});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.err.empty()) << run.err;
  const json result = json::parse(run.out);
  expect_c3_result(result, 1);
  EXPECT_EQ(result["job_id"], "tiny_valid_job");
  EXPECT_EQ(result["axes"][0]["name"], "x");
  EXPECT_EQ(result["axes"][0]["command"].size(), 201u);
  EXPECT_EQ(result["axes"][0]["control_points"].size(), 10u);
}

TEST_F(CliTest, OutputFileAndSummary) {
  const fs::path output = dir_ / "result.json";
  const ProcessOutput run = quell({"compensate", (kServerData / "tiny_valid_job.json").string(),
                                   "-o", output.string(), "--summary", "--job-id", "demo"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(run.out.empty());
  EXPECT_THAT(run.err, HasSubstr("axis x: rms error "));
  EXPECT_THAT(run.err, HasSubstr("solver: optimal"));
  const json result = json::parse(read_file(output));
  expect_c3_result(result, 1);
  EXPECT_EQ(result["job_id"], "demo");
  EXPECT_FALSE(fs::exists(output.string() + ".tmp"));
}

TEST_F(CliTest, DashReadsTheJobFromStandardInput) {
  const ProcessOutput run = quell({"compensate", "-"}, kServerData / "tiny_valid_job.json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json result = json::parse(run.out);
  expect_c3_result(result, 1);
  EXPECT_EQ(result["job_id"], "stdin");
}

TEST_F(CliTest, SeedButterflySmallJobCompensatesBothAxes) {
  const fs::path job = kSharedData / "seed_butterfly_job_small.json";
  if (!fs::exists(job)) GTEST_SKIP() << job << " is not there";
  const ProcessOutput run = quell({"compensate", job.string(), "--summary"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json result = json::parse(run.out);
  expect_c3_result(result, 2);
  for (const json& axis : result["axes"]) {
    // Compensation is the point: the predicted error must be far below the uncompensated one.
    EXPECT_LT(axis["metrics"]["rms_error"].get<double>(),
              0.1 * axis["metrics"]["uncompensated_rms_error"].get<double>())
        << axis["name"];
  }
  EXPECT_THAT(run.err, HasSubstr("contour: rms error "));
}

TEST_F(CliTest, SolverFailureExitsOneAndStillWritesTheResult) {
  // Far more control points than a 20 Hz axis can resolve at 1 kHz: the filtered basis is
  // numerically rank deficient and core reports it as a solver status, not an input error.
  json job = json::parse(read_file(kServerData / "tiny_valid_job.json"));
  job["spline"]["control_points"] = 201;
  const fs::path output = dir_ / "result.json";
  const ProcessOutput run =
      quell({"compensate", write("job.json", job.dump()).string(), "-o", output.string()});
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_THAT(run.err, HasSubstr("error: solver status '"));
  ASSERT_TRUE(fs::exists(output));
  const json result = json::parse(read_file(output));
  EXPECT_EQ(result["status"], "failed");
  EXPECT_NE(result["solver"]["status"], "optimal");
  EXPECT_TRUE(result["error"].contains("message"));
}

TEST_F(CliTest, SummarySaysWhatTheSplineSearchChose) {
  json job = json::parse(read_file(kServerData / "tiny_valid_job.json"));
  job["spline"] = {
      {"control_points", "auto"}, {"min_control_points", 8}, {"max_control_points", 12}};
  const ProcessOutput run = quell({"compensate", write("job.json", job.dump()).string(), "-o",
                                   (dir_ / "result.json").string(), "--summary"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json result = json::parse(read_file(dir_ / "result.json"));
  const int chosen = result["spline_search"]["control_points"];
  EXPECT_THAT(run.err, HasSubstr("spline search (control_points): " + std::to_string(chosen) +
                                 " control points of 5 candidates\n"));
}

}  // namespace

namespace {

// `quell serve` runs quell-serve from quell's own directory; a quell copied alone (a broken
// install) says which program it could not run instead of failing silently.
TEST_F(CliTest, ServeWithoutQuellServeBesideItNamesTheMissingProgram) {
  const fs::path lone = dir_ / "quell";
  fs::copy_file(QUELL_CLI_PATH, lone);
  fs::permissions(lone, fs::perms::owner_all);
  const ProcessOutput run = quell::testing::run_program(lone.string(), {"serve"});
  EXPECT_EQ(run.exit_code, 1) << run.err;
  EXPECT_THAT(run.err, HasSubstr("cannot run " + (dir_ / "quell-serve").string()));
  EXPECT_THAT(run.err, HasSubstr("No such file or directory"));
}

// Issue 17: a slicer's program and a machine file in, C3 with the plan and G-code out.
TEST_F(CliTest, CompensateGcodeWithMachine) {
  const fs::path gcode_out = dir_ / "disc.out.gcode";
  const ProcessOutput run =
      quell({"compensate", (kSharedData / "slicer" / "disc.gcode").string(), "--machine",
             (kSharedData / "toolpath" / "seed_printer_machine.json").string(), "--gcode",
             gcode_out.string(), "--chord-tolerance", "0.005"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json result = json::parse(run.out);
  EXPECT_EQ(result["job_id"], "disc");
  EXPECT_EQ(result["toolpath"]["source"], "gcode");
  EXPECT_EQ(result["axes"].size(), 2u);
  const std::string gcode = read_file(gcode_out);
  EXPECT_THAT(gcode, StartsWith("; Quell: the compensated command of job disc"));
  EXPECT_THAT(gcode, HasSubstr("chord tolerance 0.005 mm"));
  EXPECT_THAT(gcode, HasSubstr("\nG1 X"));
}

TEST_F(CliTest, CompensateGcodeRefusalNamesLineAndWord) {
  const fs::path part = write("bad.gcode", "G21\nG1 X1 F600\nG5 X2\n");
  const ProcessOutput run =
      quell({"compensate", part.string(), "--machine",
             (kSharedData / "toolpath" / "seed_printer_machine.json").string()});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_THAT(run.err, HasSubstr("error: toolpath.gcode: line 3, word 'G5': unknown G word"));
}

}  // namespace
