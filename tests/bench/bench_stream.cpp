// Limited look-ahead throughput: the streaming compensator on 60 s at 10 kHz, knot spacing
// 100 samples (issue 3), without and with command velocity/acceleration limits, and its memory
// as the stream grows tenfold. Figures go into README.md.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>

#include "../test_plants.hpp"
#include "quell/streaming.hpp"

namespace {

/// A smooth multi-sine path at rest at t = 0, in mm.
std::vector<double> path(long samples, double ts) {
  std::vector<double> x(samples);
  for (long k = 0; k < samples; ++k) {
    const double t = k * ts, ramp = std::min(1.0, t * t);
    x[k] = ramp * (3 * std::sin(2 * std::numbers::pi * 1.3 * t) +
                   2 * std::sin(2 * std::numbers::pi * 0.7 * t) - 3 * std::sin(0.0));
  }
  return x;
}

quell::StreamSettings settings(bool limits, bool warm_start = true) {
  quell::StreamSettings s{.sample_time_s = 1e-4,
                          .degree = 5,
                          .knot_spacing_samples = 100,
                          .window_samples = 2000,
                          .commit_samples = 1000};
  s.warm_start = warm_start;
  if (limits) {  // the path peaks near 30 mm/s and 240 mm/s^2: these limits bind
    s.limits.command.velocity() = 28.0;
    s.limits.command.acceleration() = 230.0;
  }
  return s;
}

void run_stream(benchmark::State& state, bool limits, bool warm_start = true) {
  const long samples = state.range(0);
  const std::vector<double> x = path(samples, 1e-4);
  std::vector<double> command;
  command.reserve(samples);
  std::size_t retained = 0;
  for (auto _ : state) {
    quell::StreamingCompensator c(quell::testing::seed_x(), settings(limits, warm_start));
    command.clear();
    for (long k = 0; k < samples; k += 100)
      c.push(std::span<const double>(x.data() + k, std::min<long>(100, samples - k)), command);
    retained = c.retained_values();
    if (c.finish(command) != quell::SolverStatus::kOptimal)
      state.SkipWithError(c.message().c_str());
    benchmark::DoNotOptimize(command.data());
  }
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(samples), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["retained_values"] = static_cast<double>(retained);
}

void BM_Stream_Unconstrained(benchmark::State& state) {
  run_stream(state, false);
}
void BM_Stream_VelocityAccelerationLimits(benchmark::State& state) {
  run_stream(state, true);
}
void BM_Stream_VelocityAccelerationLimits_ColdStart(benchmark::State& state) {
  run_stream(state, true, false);  // every window's QP from the unconstrained minimum
}
// 60 s and 600 s at 10 kHz.
BENCHMARK(BM_Stream_Unconstrained)->Arg(600'000)->Arg(6'000'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Stream_VelocityAccelerationLimits)->Arg(600'000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Stream_VelocityAccelerationLimits_ColdStart)
    ->Arg(600'000)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
