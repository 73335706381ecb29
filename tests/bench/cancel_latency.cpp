// Cancel inside an axis's solve (issue 18): a job is cancelled while compensate() is in one of
// its long phases, and the time from the request to compensate() returning is measured. Goal:
// <= 0.5 s in every phase. Markdown table on stdout (tests/bench/README.md).
// Usage: quell_bench_cancel [--samples N]
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "../test_plants.hpp"
#include "patent_path.hpp"
#include "quell/job.hpp"

namespace {

using Clock = std::chrono::steady_clock;

quell::CompensationJob one_axis_job(long samples) {
  const auto path = quell::bench::butterfly(samples, static_cast<double>(samples - 1) * 1e-4,
                                            quell::bench::seed_scale());
  quell::CompensationJob job;
  job.sample_time_s = 1e-4;
  job.axes.push_back({"x", path.x, quell::testing::seed_x()});
  job.spline = {.degree = 5, .knot_spacing_samples = 200};
  return job;
}

struct Phase {
  const char* name;
  quell::CompensationJob job;
  double cancel_at;  ///< fraction of the work reached before the cancel is asked
};

/// Runs the job on a thread, asks for cancel once the progress reaches `cancel_at`, and returns
/// {ms from the request to compensate() returning, whether it came back cancelled}.
std::pair<double, bool> cancel_latency(const Phase& phase) {
  std::atomic<bool> cancel{false}, reached{false}, done{false};
  quell::SolverStatus status{};
  std::thread solver([&] {
    status = quell::compensate(phase.job, [&](double f) {
               if (f >= phase.cancel_at) reached = true;
               return !cancel.load();
             }).solver.status;
    done = true;  // also when the phase was never reached: that run counts as not cancelled
  });
  while (!reached && !done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto asked = Clock::now();
  cancel = true;
  solver.join();
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - asked).count();
  return {ms, status == quell::SolverStatus::kCancelled};
}

}  // namespace

int main(int argc, char** argv) {
  long samples = 1000001;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--samples") == 0) samples = std::atol(argv[++i]);
  const quell::CompensationJob free = one_axis_job(samples);
  const quell::CompensationResult unlimited = quell::compensate(free);
  if (!unlimited.succeeded()) {
    std::printf("the unconstrained job failed: %s\n", unlimited.solver.message.c_str());
    return 1;
  }
  const quell::DerivativePeaks peak = unlimited.axes[0].metrics.command_peak;
  quell::CompensationJob command = free, output = free;
  command.limits.command.velocity() = 0.8 * peak.velocity;
  command.limits.command.acceleration() = 0.8 * peak.acceleration;
  output.limits.output.velocity() = 0.9 * peak.velocity;
  const Phase phases[] = {
      {"stage-form factorization (no limits)", free, 0.1},
      {"interior point (binding command limits)", command, 0.4},
      {"dual active set (binding output velocity)", output, 0.3},
  };
  std::printf("| phase (%ld samples, %d control points) | cancel to return, ms | status |\n",
              samples, static_cast<int>(unlimited.axes[0].control_points.size()));
  std::printf("|---|---|---|\n");
  bool all = true;
  for (const Phase& phase : phases) {
    const auto [ms, cancelled] = cancel_latency(phase);
    all = all && cancelled;
    std::printf("| %s | %.1f | %s |\n", phase.name, ms, cancelled ? "cancelled" : "NOT cancelled");
  }
  return all ? 0 : 1;
}
