// Online learning over DDS: a real service, the example controller running a simulated "true"
// machine (--simulate-plant) whose measured output goes back on quell/measurements, and the
// refined models coming back as CommandSegment.model_revision. Reference figures from
// tests/reference/stream_learning_reference.py (the limited look-ahead with the true plant).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "dds_support.hpp"
#include "quell/dds/convert.hpp"

namespace quell::testing {
namespace {

using nlohmann::json;
using namespace std::chrono_literals;

constexpr double kFrequencyFactor = 1.05, kDampingFactor = 1.3;

// The stream of tests/reference/stream_learning_reference.py: the seed path forward, then
// time-reversed, five times (10001 + 9 * 10000 samples).
std::vector<double> back_and_forth(const std::vector<double>& x) {
  std::vector<double> out(x);
  for (int i = 1; i < 10; ++i) {
    if (i % 2)
      out.insert(out.end(), x.rbegin() + 1, x.rend());
    else
      out.insert(out.end(), x.begin() + 1, x.end());
  }
  return out;
}

// Table 1 with every frequency x f, damping x d, residues x f^2.
json corner(json plant) {
  for (json& mode : plant["model"]["modes"]) {
    mode["frequency_hz"] = mode["frequency_hz"].get<double>() * kFrequencyFactor;
    mode["damping_ratio"] = mode["damping_ratio"].get<double>() * kDampingFactor;
    mode["alpha"] = mode["alpha"].get<double>() * kFrequencyFactor * kFrequencyFactor;
    mode["beta"] = mode["beta"].get<double>() * kFrequencyFactor * kFrequencyFactor;
  }
  return plant;
}

// The script's last-second RMS of `run` ("true_model" or "nominal_model") on this corner.
double reference_last_second(std::size_t axis, const char* run = "true_model") {
  const json ref =
      json::parse(read_text(fs::path(QUELL_REFERENCE_DIR) / "stream_learning_reference.json"));
  for (const json& entry : ref["corners"])
    if (entry["frequency_factor"] == kFrequencyFactor && entry["damping_factor"] == kDampingFactor)
      return entry["axes"][axis][run]["last_second_rms_error"];
  return std::numeric_limits<double>::quiet_NaN();
}

TEST(DdsLearning, ASimulatedMachineTeachesTheStreamItsPlant) {
  const int domain = 74;
  TempDir dir;
  ServerProcess server(dir.path() / "data", dds_serve_args(domain));
  ASSERT_TRUE(server.started()) << server.banner();

  json job = load_job("seed_butterfly_job.json");
  json truth = {{"plants", json::array()}};
  for (json& axis : job["axes"]) {
    axis["desired"] = back_and_forth(doubles(axis["desired"]));
    truth["plants"].push_back(corner(axis["plant"]));
  }
  const fs::path job_path = dir.path() / "job.json", truth_path = dir.path() / "truth.json";
  std::ofstream(job_path) << job.dump();
  std::ofstream(truth_path) << truth.dump();
  const fs::path stats_path = dir.path() / "stats.json", csv = dir.path() / "stream.csv";
  const std::string options =
      R"({"limits": {"command": {"velocity": 100, "acceleration": 8000}},
          "learning": {"online": true, "delay_samples": 3}})";
  // Quarter real time (2.5 kHz, 40 s): the fits (1-3 s each on this 2-core machine under load,
  // on the service's nice-10 fit thread, both axes in turn) run while the stream goes on; at
  // 10 kHz only 2-3 per axis finish in time on a loaded machine and the last second depends
  // on when they did (seen: 1.0e-6 mm, 6e-6 mm); at 5 kHz it failed once while a sanitizer
  // build ran beside the tests, as CI's does.
  const ProgramRun controller = run_program(QUELL_CONTROLLER_PATH, {"--dds-domain",
                                                                    std::to_string(domain),
                                                                    "--dds-qos",
                                                                    QUELL_QOS_FILE,
                                                                    "--job",
                                                                    job_path.string(),
                                                                    "--options",
                                                                    options,
                                                                    "--knot-spacing",
                                                                    "100",
                                                                    "--simulate-plant",
                                                                    truth_path.string(),
                                                                    "--delay-samples",
                                                                    "3",
                                                                    "--rate-hz",
                                                                    "2500",
                                                                    "--stats-json",
                                                                    stats_path.string(),
                                                                    "--csv",
                                                                    csv.string(),
                                                                    "--wait",
                                                                    "30"});
  ASSERT_EQ(controller.exit_code, 0) << controller.out << controller.err;
  const json stats = json::parse(read_text(stats_path))["streams"][0];
  EXPECT_EQ(stats["status"], "finished");
  EXPECT_EQ(stats["command_samples"], 100001);
  EXPECT_EQ(stats["measurements_refused"], 0);
  EXPECT_GT(stats["measurements_sent"], 900);
  // Later command segments come from refined models.
  EXPECT_GT(stats["model_revision"].get<int>(), 0) << stats["revisions"].dump();
  for (std::size_t a = 0; a < 2; ++a) {
    const json& tracking = stats["tracking"][a];
    const double reference = reference_last_second(a);
    std::printf("axis %zu: last second %.4g mm over DDS (reference, true plant: %.4g mm)\n", a,
                tracking["last_second_rms_error"].get<double>(), reference);
    // Noise-free measurements (with noise the fits' timing on a loaded machine decided the
    // last second; the core test runs the noisy cases with the fits in step). 2x the true
    // plant's figure, as the brief asks: the first fit (from the stream's start) finds the
    // plant, and later windows' fits, compared like with like (the current model with its
    // free response fitted too), no longer replace it (1.0x in 7 runs on 2026-12-22; 1.3x-52x
    // before that fix, when a later window's fit always looked better).
    EXPECT_LE(tracking["last_second_rms_error"].get<double>(), 2 * reference) << "axis " << a;
    const double nominal = reference_last_second(a, "nominal_model");
    EXPECT_LT(tracking["last_second_rms_error"].get<double>(), 0.01 * nominal)
        << "axis " << a << ": not 100 times better than without learning";
  }
  // The CSV carries the true and the measured output beside desired and command.
  std::ifstream file(csv);
  std::string header;
  std::getline(file, header);
  EXPECT_EQ(header,
            "sample,t_s,x_desired,x_command,x_true,x_measured,y_desired,y_command,y_true,"
            "y_measured");
}

class DdsMeasurementErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(dir_.path() / "data", dds_serve_args(75));
    ASSERT_TRUE(server_->started()) << server_->banner();
    controller_ = std::make_unique<dds::Controller>(controller_config(75));
    ASSERT_TRUE(controller_->wait_for_service(20s));
  }

  // Opens stream `id` (both seed axes, zeros) with these options; returns the reply.
  dds::CommandSegment open(const std::string& id, const std::string& options) {
    const json job = load_job("seed_butterfly_job.json");
    dds::TrajectorySegment s;
    s.stream_id(id);
    s.sample_time_s(1e-4);
    s.options_json(options);
    for (const json& axis : job["axes"]) {
      dds::StreamAxis declared;
      declared.name(axis["name"]);
      declared.plant().push_back(dds::plant_from_c1(axis["plant"], ""));
      s.axes().push_back(declared);
      s.samples().emplace_back(2500, 0.0);
    }
    EXPECT_TRUE(controller_->send_segment(s));
    return controller_->next_command(id, 30s).value_or(dds::CommandSegment());
  }

  dds::MeasurementSegment measurement(const std::string& id, std::uint64_t first,
                                      std::size_t axes = 2, std::size_t samples = 100) {
    dds::MeasurementSegment m;
    m.stream_id(id);
    m.first_sample(first);
    for (std::size_t a = 0; a < axes; ++a) m.outputs().emplace_back(samples, 0.0);
    return m;
  }

  dds::MeasurementStatus refusal(const dds::MeasurementSegment& m) {
    EXPECT_TRUE(controller_->send_measurement(m));
    const auto status = controller_->next_measurement_status(m.stream_id(), 20s);
    if (!status) {
      ADD_FAILURE() << "no status for a refused measurement of " << m.stream_id();
      return {};
    }
    return *status;
  }

  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<dds::Controller> controller_;
};

TEST_F(DdsMeasurementErrors, EachBadMeasurementGetsAStatusNamingTheFieldAndChangesNothing) {
  EXPECT_EQ(refusal(measurement("nobody", 0)).status(), "unknown_stream");

  ASSERT_EQ(open("plain", "").status(), "ok");
  EXPECT_EQ(refusal(measurement("plain", 0)).status(), "not_learning");

  const dds::CommandSegment opened = open("learning", R"({"learning": {"online": true}})");
  ASSERT_EQ(opened.status(), "ok");
  ASSERT_EQ(opened.commands().front().size(), 500u);  // 2500 samples less the delay W = 2000
  dds::MeasurementStatus status = refusal(measurement("learning", 0, 1));
  EXPECT_EQ(status.status(), "invalid");
  EXPECT_EQ(status.error_field(), "outputs");
  dds::MeasurementSegment nan = measurement("learning", 0);
  nan.outputs()[1][3] = std::nan("");
  status = refusal(nan);
  EXPECT_EQ(status.error_field(), "outputs[1][3]");
  status = refusal(measurement("learning", 400, 2, 200));  // 500 command samples sent
  EXPECT_EQ(status.error_field(), "first_sample");
  dds::MeasurementSegment position = measurement("learning", 0);
  position.quantity("velocity");
  EXPECT_EQ(refusal(position).error_field(), "quantity");
  // Nothing of that was taken: measurements from sample 0 are still welcome, without a reply.
  EXPECT_TRUE(controller_->send_measurement(measurement("learning", 0, 2, 500)));
  EXPECT_FALSE(controller_->next_measurement_status("learning", 500ms).has_value());
  // Overlapping what was just taken: refused.
  EXPECT_EQ(refusal(measurement("learning", 400)).error_field(), "first_sample");
}

TEST_F(DdsMeasurementErrors, ABadLearningSectionRefusesSegmentZero) {
  const dds::CommandSegment reply = open("s", R"({"learning": {"online": "yes"}})");
  EXPECT_EQ(reply.status(), "invalid");
  EXPECT_EQ(reply.error_field(), "options_json.learning.online");
  const dds::CommandSegment refit =
      open("t", R"({"learning": {"online": true, "refit_samples": 5}})");
  EXPECT_EQ(refit.status(), "invalid");
  EXPECT_EQ(refit.error_field(), "options_json.learning.refit_samples");
}

}  // namespace
}  // namespace quell::testing
