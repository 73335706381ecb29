// A large slicer job end to end (issue 17): the slicer disc (tests/data/slicer/disc.gcode)
// stacked into COPIES copies of its two layers (each copy 0.4 mm higher, E reset between
// copies), about 20,000 moves, generated here (not committed). Times read_gcode and
// plan_toolpath separately (median of REPEATS runs, wall clock; goal: planning <= 1 s), then
// the whole job through `quell compensate` (a child process: read, plan, compensate X and Y,
// write the result) and reports its throughput in samples/s. A job may have at most 100,000
// spline control points: the default knots every 10 ms stop at 1000 s of motion, so a longer
// plan runs as a C2 job {"machine", "spline": {"knot_spacing_samples": S}} with the smallest
// S >= 10 that fits (printed); the look-ahead stays the toolpath default (40 spans, half
// committed).
//
//   quell_bench_toolpath [COPIES] [REPEATS] [--keep PATH]
//
// --keep PATH: write the generated G-code there (and leave it) instead of a temporary file.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "quell/path_planner.hpp"
#include "quell/toolpath.hpp"

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Header (to the first layer change), the two layers (to the end of the print), the footer.
std::string stacked_disc(int copies) {
  std::istringstream in(slurp(QUELL_TEST_DATA_DIR "/slicer/disc.gcode"));
  std::vector<std::string> header, body, footer;
  std::string line;
  int part = 0;
  while (std::getline(in, line)) {
    if (part == 0 && line.starts_with("G1 Z0.200")) part = 1;
    if (part == 1 && line.starts_with("; Filament-specific end gcode")) part = 2;
    (part == 0 ? header : part == 1 ? body : footer).push_back(line);
  }
  const std::regex z_word(R"(Z([0-9.]+))");
  std::string out;
  for (const std::string& l : header) out += l + '\n';
  for (int c = 0; c < copies; ++c) {
    if (c > 0) out += "G92 E0\n";
    for (const std::string& l : body) {
      std::smatch m;
      if (l.starts_with("G1 Z") && std::regex_search(l, m, z_word)) {
        char z[32];
        std::snprintf(z, sizeof z, "Z%.3f", std::stod(m[1].str()) + 0.4 * c);
        out += m.prefix().str() + z + m.suffix().str() + '\n';
      } else {
        out += l + '\n';
      }
    }
  }
  for (const std::string& l : footer) out += l + '\n';
  return out;
}

struct Machine {
  quell::MachineKinematics kinematics;
  quell::GcodeReadOptions reader;
};

Machine read_machine(const std::string& path) {
  const auto j = nlohmann::json::parse(slurp(path));
  Machine m;
  m.kinematics.sample_time_s = j.at("sample_time_s").get<double>();
  m.kinematics.junction_deviation_mm = j.value("junction_deviation_mm", 0.013);
  m.kinematics.rapid_feed_mm_s = j.value("rapid_feed_mm_s", 0.0);
  m.kinematics.profile = j.value("profile", std::string("trapezoid")) == "s_curve"
                             ? quell::FeedProfile::kSCurve
                             : quell::FeedProfile::kTrapezoid;
  m.reader.axis_present.fill(false);
  const std::string names = "xyze";
  for (const auto& axis : j.at("axes")) {
    const auto i = static_cast<int>(names.find(axis.at("name").get<std::string>()));
    m.reader.axis_present[i] = true;
    quell::AxisKinematics& k = m.kinematics.axes[i];
    k.velocity = axis.at("velocity").get<double>();
    k.acceleration = axis.at("acceleration").get<double>();
    if (axis.contains("jerk")) k.jerk = axis.at("jerk").get<double>();
    if (axis.contains("travel"))
      m.reader.travel[i] = quell::AxisTravel{.min = axis.at("travel")[0].get<double>(),
                                             .max = axis.at("travel")[1].get<double>()};
  }
  return m;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int copies = 64, repeats = 5;
  std::string keep;
  std::vector<int> numbers;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--keep" && i + 1 < argc)
      keep = argv[++i];
    else
      numbers.push_back(std::stoi(a));
  }
  if (!numbers.empty()) copies = numbers[0];
  if (numbers.size() > 1) repeats = numbers[1];

  const std::string machine_path = QUELL_TEST_DATA_DIR "/toolpath/seed_printer_machine.json";
  const Machine machine = read_machine(machine_path);
  const std::string gcode = stacked_disc(copies);

  std::vector<double> read_s, plan_s;
  quell::Toolpath path;
  quell::PlannedToolpath plan;
  for (int r = 0; r < repeats; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    path = quell::read_gcode(gcode, machine.reader);
    read_s.push_back(seconds_since(t0));
    t0 = std::chrono::steady_clock::now();
    plan = quell::plan_toolpath(path, machine.kinematics);
    plan_s.push_back(seconds_since(t0));
  }
  std::printf(
      "G-code: %d copies of the disc's 2 layers, %.2f MB, %zu moves (%zu merged), "
      "%zu segments, %zu blends, %zu stops\n",
      copies, static_cast<double>(gcode.size()) / 1e6, path.moves.size(), plan.merged_moves,
      plan.segments, plan.blends, plan.stops);
  std::printf("plan: %.1f s of motion, %zu samples at %.0f ms\n", plan.duration_s, plan.samples(),
              plan.sample_time_s * 1e3);
  std::printf("read_gcode:    median %8.1f ms (min %.1f, %d runs)\n", median(read_s) * 1e3,
              *std::min_element(read_s.begin(), read_s.end()) * 1e3, repeats);
  std::printf("plan_toolpath: median %8.1f ms (min %.1f, %d runs; goal <= 1000 ms)\n",
              median(plan_s) * 1e3, *std::min_element(plan_s.begin(), plan_s.end()) * 1e3, repeats);

  // The whole job through the CLI (read, plan, compensate the X and Y plants, write JSON).
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::filesystem::path program =
      keep.empty() ? dir / ("quell_bench_toolpath_" + std::to_string(getpid()) + ".gcode")
                   : std::filesystem::path(keep);
  const std::filesystem::path result = program.string() + ".result.json";
  const std::filesystem::path job = program.string() + ".job.json";
  std::ofstream(program) << gcode;
  // Samples of the job: the plan and the default 0.3 s settle hold; degree 5 (the default).
  const double ts = machine.kinematics.sample_time_s;
  const double total = static_cast<double>(plan.samples()) + std::ceil(0.3 / ts);
  double spacing = std::max(1.0, std::round(0.01 / ts));
  while (std::ceil(total / spacing) + 5 > 100000) spacing += 1;
  std::ofstream(job) << nlohmann::json{
      {"machine", nlohmann::json::parse(slurp(machine_path))},
      {"spline", {{"degree", 5}, {"knot_spacing_samples", spacing}}}};
  std::printf("job: knots every %.0f samples\n", spacing);
  std::fflush(stdout);
  const std::string command = std::string(QUELL_CLI_PATH) + " compensate " + program.string() +
                              " --machine " + job.string() + " -o " + result.string();
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = std::system(command.c_str());
  const double job_s = seconds_since(t0);
  if (rc != 0) {
    std::fprintf(stderr, "quell compensate failed (%d): %s\n", rc, command.c_str());
    return 1;
  }
  const auto out = nlohmann::json::parse(slurp(result.string()));
  const auto samples = out.at("toolpath").at("samples").get<double>();
  std::printf(
      "quell compensate (whole job, one run): %.2f s wall, %.0f samples -> %.0f samples/s"
      " (solve %.0f ms, result %.0f MB)\n",
      job_s, samples, samples / job_s, out.at("solver").at("solve_ms").get<double>(),
      static_cast<double>(std::filesystem::file_size(result)) / 1e6);
  std::filesystem::remove(result);
  std::filesystem::remove(job);
  if (keep.empty()) std::filesystem::remove(program);
  return 0;
}
