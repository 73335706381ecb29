// The max-error objective and travel limits (issue 21) against the plain 2-norm solve of the
// same job (Google Benchmark). Figures are reported in README.md.
#include <benchmark/benchmark.h>

#include "core/reference.hpp"
#include "quell/job.hpp"

namespace {

using quell::CompensationJob;
using quell::ErrorNorm;

CompensationJob seed() {
  return quell::testing::load_seed_job("seed_butterfly_job.json");
}

/// A travel the free 2-norm command leaves by 2 % of its span at the top, on every axis.
CompensationJob seed_with_travel() {
  CompensationJob job = seed();
  const quell::CompensationResult free = quell::compensate(job);
  for (const quell::AxisResult& axis : free.axes) {
    const double top = axis.command.maxCoeff(), bottom = axis.command.minCoeff();
    job.limits.command.position.push_back({std::nullopt, top - 0.02 * (top - bottom)});
  }
  return job;
}

void run(benchmark::State& state, const CompensationJob& job) {
  for (auto _ : state) {
    const quell::CompensationResult r = quell::compensate(job);
    if (!r.succeeded()) state.SkipWithError(r.solver.message.c_str());
    benchmark::DoNotOptimize(r);
  }
}

void BM_Seed_TwoNorm(benchmark::State& state) {
  run(state, seed());
}
BENCHMARK(BM_Seed_TwoNorm)->Unit(benchmark::kMillisecond);

void BM_Seed_NormInf(benchmark::State& state) {
  CompensationJob job = seed();
  job.objective.norm = ErrorNorm::kInf;
  run(state, job);
}
BENCHMARK(BM_Seed_NormInf)->Unit(benchmark::kMillisecond);

void BM_Seed_MaxErrorWeight1(benchmark::State& state) {
  CompensationJob job = seed();
  job.objective.max_error_weight = 1;
  run(state, job);
}
BENCHMARK(BM_Seed_MaxErrorWeight1)->Unit(benchmark::kMillisecond);

void BM_Seed_TwoNorm_CommandTravel(benchmark::State& state) {
  run(state, seed_with_travel());
}
BENCHMARK(BM_Seed_TwoNorm_CommandTravel)->Unit(benchmark::kMillisecond);

void BM_Seed_TwoNorm_OutputTravel(benchmark::State& state) {
  CompensationJob job = seed_with_travel();
  std::swap(job.limits.command.position, job.limits.output.position);
  run(state, job);
}
BENCHMARK(BM_Seed_TwoNorm_OutputTravel)->Unit(benchmark::kMillisecond);

void BM_Seed_NormInf_CommandTravel(benchmark::State& state) {
  CompensationJob job = seed_with_travel();
  job.objective.norm = ErrorNorm::kInf;
  run(state, job);
}
BENCHMARK(BM_Seed_NormInf_CommandTravel)->Unit(benchmark::kMillisecond);

/// The seed path stretched to 10x the samples (1e5 per axis) and 101 control points.
CompensationJob long_seed() {
  CompensationJob job = seed();
  for (quell::AxisJob& axis : job.axes) {
    const Eigen::VectorXd& x = axis.desired;
    Eigen::VectorXd stretched((x.size() - 1) * 10 + 1);
    for (Eigen::Index k = 0; k < stretched.size(); ++k) {
      const Eigen::Index i = std::min<Eigen::Index>(k / 10, x.size() - 2);
      const double f = (k - 10.0 * i) / 10.0;
      stretched(k) = (1 - f) * x(i) + f * x(i + 1);
    }
    axis.desired = stretched;
  }
  job.spline.control_points = 101;
  return job;
}

void BM_Long_TwoNorm(benchmark::State& state) {
  run(state, long_seed());
}
BENCHMARK(BM_Long_TwoNorm)->Unit(benchmark::kMillisecond);

void BM_Long_NormInf(benchmark::State& state) {
  CompensationJob job = long_seed();
  job.objective.norm = ErrorNorm::kInf;
  run(state, job);
}
BENCHMARK(BM_Long_NormInf)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
