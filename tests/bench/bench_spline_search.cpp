// Chosen B-spline parameters (claim 8): the cost of a spline search against the plain 2-norm
// solve of the same seed job (Google Benchmark). Figures in README.md.
#include <benchmark/benchmark.h>

#include "core/reference.hpp"
#include "job_spline.hpp"
#include "quell/job.hpp"

namespace {

using quell::SplineSearchSpec;

quell::CompensationJob seed(const char* file = "seed_butterfly_job.json") {
  return quell::testing::load_seed_job(file);
}

quell::CompensationJob searched(quell::CompensationJob job, SplineSearchSpec search) {
  if (search.mode == SplineSearchSpec::Mode::kControlPoints) job.spline.control_points.reset();
  job.spline.search = search;
  return job;
}

void run(benchmark::State& state, const quell::CompensationJob& job) {
  std::size_t candidates = 0;
  int chosen = 0;
  for (auto _ : state) {
    const quell::CompensationResult r = quell::compensate(job);
    if (!r.succeeded()) state.SkipWithError(r.solver.message.c_str());
    if (r.spline_search) {
      candidates = r.spline_search->trajectory.size();
      chosen = r.spline_search->chosen_control_points;
    }
    benchmark::DoNotOptimize(r);
  }
  state.counters["candidates"] = static_cast<double>(candidates);
  state.counters["chosen"] = chosen;
}

// The baseline: the seed job as given, 51 control points, one 2-norm solve.
void BM_Seed_Plain51(benchmark::State& state) {
  run(state, seed());
}
BENCHMARK(BM_Seed_Plain51)->Unit(benchmark::kMillisecond);

// One search candidate: the same solve without the contour metric.
void BM_Seed_Candidate51(benchmark::State& state) {
  const quell::CompensationJob job = seed();
  for (auto _ : state) benchmark::DoNotOptimize(quell::detail::compensate_axes(job, {}, false));
}
BENCHMARK(BM_Seed_Candidate51)->Unit(benchmark::kMillisecond);

// Target 7e-4 from degree + 1: every count 6..51 solved (46 candidates), then the chosen.
void BM_Seed_Auto_Target_From6(benchmark::State& state) {
  run(state, searched(seed(), {.target_rms = 7e-4, .max_control_points = 100}));
}
BENCHMARK(BM_Seed_Auto_Target_From6)->Unit(benchmark::kMillisecond);

// The same target from a user's lower bound of 40: 12 candidates.
void BM_Seed_Auto_Target_From40(benchmark::State& state) {
  run(state,
      searched(seed(), {.target_rms = 7e-4, .min_control_points = 40, .max_control_points = 60}));
}
BENCHMARK(BM_Seed_Auto_Target_From40)->Unit(benchmark::kMillisecond);

// No target: the best of 40..60, all 21 solved.
void BM_Seed_Auto_Best_40_60(benchmark::State& state) {
  run(state, searched(seed(), {.min_control_points = 40, .max_control_points = 60}));
}
BENCHMARK(BM_Seed_Auto_Best_40_60)->Unit(benchmark::kMillisecond);

// Adaptive knots from 30 uniform control points to the target 1e-3 (budget 60).
void BM_Seed_Adaptive_From30(benchmark::State& state) {
  quell::CompensationJob job = seed();
  job.spline.control_points = 30;
  run(state, searched(job, {.mode = SplineSearchSpec::Mode::kAdaptiveKnots,
                            .target_rms = 1e-3,
                            .max_control_points = 60}));
}
BENCHMARK(BM_Seed_Adaptive_From30)->Unit(benchmark::kMillisecond);

// With the patent's v/a limits (the QP per candidate): plain vs the best of 44..56.
void BM_SeedLimits_Plain51(benchmark::State& state) {
  run(state, seed("seed_butterfly_limits_job.json"));
}
BENCHMARK(BM_SeedLimits_Plain51)->Unit(benchmark::kMillisecond);

void BM_SeedLimits_Auto_Best_44_56(benchmark::State& state) {
  run(state, searched(seed("seed_butterfly_limits_job.json"),
                      {.min_control_points = 44, .max_control_points = 56}));
}
BENCHMARK(BM_SeedLimits_Auto_Best_44_56)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
