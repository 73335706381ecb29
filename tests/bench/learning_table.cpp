// Learning from the machine (issue 16): the Markdown table of tests/bench/README.md. Seed job,
// patent limits, model = Table 1, truth = Table 1 with frequencies x0.95/x1.05 and dampings
// x0.7/x1.3, noise 0 and 1 um RMS. Errors are RMS of x_d - y_true (noise-free) in um; the
// true-plant FBS column comes from tests/reference/learning_reference.py.
//
//   build/release/tests/bench/quell_bench_learning [--runs N]
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/learning_series.hpp"
#include "core/reference.hpp"

namespace {

using namespace quell;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 5;
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--runs") == 0 && i + 1 < argc) runs = std::atoi(argv[++i]);
  const nlohmann::json ref =
      testing::read_json(std::string(QUELL_REFERENCE_DIR) + "/learning_reference.json");
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  job.limits.command.velocity() = 100.0;
  job.limits.command.acceleration() = 8000.0;

  std::printf(
      "| truth (f, zeta) | noise | axis | true-plant FBS | run 0 (model) | run 1 | "
      "run 1 / true | runs 1..%d | run %d / true | worst rise | wall per axis and run "
      "[ms] |\n",
      runs, runs);
  std::printf("|---|---:|---|---:|---:|---:|---:|---|---:|---:|---:|\n");
  int corner_index = 0;
  for (const auto& corner : ref.at("corners")) {
    std::vector<ModalModel> truths;
    for (const auto& axis : corner.at("axes"))
      truths.push_back(testing::modal_from(axis.at("truth")));
    for (const double noise : {0.0, 1e-3}) {
      const auto t0 = std::chrono::steady_clock::now();
      const std::vector<testing::SeriesRun> series =
          testing::learning_series(job, truths, noise, 99 + corner_index, runs);
      const double series_s = seconds_since(t0);
      // Refinement and solve, per axis and run (the series' wall time shared out).
      const double refine_ms = 1e3 * series_s / (2.0 * runs);
      for (std::size_t a = 0; a < job.axes.size(); ++a) {
        const double truth_fbs = corner.at("axes").at(a).at("true_fbs_rms").get<double>();
        std::string text;
        double worst_rise = 0;
        for (std::size_t k = 1; k < series.size(); ++k) {
          text += (k > 1 ? ", " : "") + std::to_string(series[k].true_rms[a] * 1e3).substr(0, 5);
          worst_rise = std::max(worst_rise, series[k].true_rms[a] / series[k - 1].true_rms[a] - 1);
        }
        std::printf(
            "| %.2f, %.1f | %s | %s | %.3f | %.1f | %.3f | %.3f | %s | %.3f | %+.3f %% | %.0f |\n",
            corner.at("frequency_scale").get<double>(), corner.at("damping_scale").get<double>(),
            noise > 0 ? "1 um" : "0", job.axes[a].name.c_str(), truth_fbs * 1e3,
            series[0].true_rms[a] * 1e3, series[1].true_rms[a] * 1e3,
            series[1].true_rms[a] / truth_fbs, text.c_str(), series.back().true_rms[a] / truth_fbs,
            100 * worst_rise, refine_ms);
      }
    }
    ++corner_index;
  }
  return 0;
}
