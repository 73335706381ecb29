// Claim 11: the joint solve of a coupled group against the plain per-axis solve on the same
// axes (each on its diagonal channel G_jj). Figures in README.md ("Coupled axes").
#include <benchmark/benchmark.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "core/reference.hpp"
#include "quell/job.hpp"
#include "quell/mimo.hpp"

namespace {

using quell::testing::to_matrix;

/// tests/data/coupled/hframe_job.json with its move repeated `repeats` times (y mirrored on odd
/// repeats so that the path stays continuous), 100 control points per repeat.
quell::CompensationJob hframe(int repeats, bool coupled) {
  std::ifstream in(std::string(QUELL_TEST_DATA_DIR) + "/coupled/hframe_job.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  quell::CompensationJob job;
  job.sample_time_s = j.at("sample_time_s");
  const auto& model = j.at("coupled")[0].at("plant").at("model");
  const quell::MimoStateSpaceModel ss{to_matrix(model.at("a")), to_matrix(model.at("b")),
                                      to_matrix(model.at("c")), to_matrix(model.at("d")),
                                      std::nullopt};
  const quell::MimoSystem sys = quell::to_state_space(ss);
  for (std::size_t a = 0; a < 2; ++a) {
    const std::vector<double> once = j.at("axes")[a].at("desired").get<std::vector<double>>();
    const auto E = static_cast<Eigen::Index>(once.size()) - 1;
    Eigen::VectorXd x(E * repeats + 1);
    const double y_flip = once.front() + once.back();  // y: 5 -> 20, mirrored 20 -> 5
    for (int r = 0; r < repeats; ++r)
      for (Eigen::Index k = 0; k <= E; ++k)
        x(r * E + k) = (a == 1 && r % 2 == 1) ? y_flip - once[k] : once[k];
    const quell::LinearSystem g = quell::channel(sys, static_cast<int>(a), static_cast<int>(a));
    quell::StateSpaceModel diagonal{g.A, g.B, g.C, Eigen::MatrixXd::Constant(1, 1, g.D)};
    job.axes.push_back({a == 0 ? "x" : "y", x, diagonal, {}});
  }
  if (coupled) job.coupled.push_back({{"x", "y"}, ss});
  job.spline.degree = 5;
  job.spline.control_points = 100 * repeats + 1;
  return job;
}

void BM_Coupled_Joint(benchmark::State& state) {
  const quell::CompensationJob job = hframe(static_cast<int>(state.range(0)), true);
  for (auto _ : state) benchmark::DoNotOptimize(quell::compensate(job));
  state.counters["samples"] = static_cast<double>(job.axes[0].desired.size());
}
BENCHMARK(BM_Coupled_Joint)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

void BM_Coupled_PerAxis(benchmark::State& state) {
  const quell::CompensationJob job = hframe(static_cast<int>(state.range(0)), false);
  for (auto _ : state) benchmark::DoNotOptimize(quell::compensate(job));
  state.counters["samples"] = static_cast<double>(job.axes[0].desired.size());
}
BENCHMARK(BM_Coupled_PerAxis)->Arg(1)->Arg(2)->Arg(4)->Unit(benchmark::kMillisecond);

void BM_Coupled_JointVelocityLimit(benchmark::State& state) {
  quell::CompensationJob job = hframe(static_cast<int>(state.range(0)), true);
  job.limits.command.velocity() = 180;  // binds: the desired X move peaks at 256 mm/s
  for (auto _ : state) benchmark::DoNotOptimize(quell::compensate(job));
}
BENCHMARK(BM_Coupled_JointVelocityLimit)->Arg(1)->Unit(benchmark::kMillisecond);

// Limited look-ahead (W 200, B 100): the joint windows (coupled_windowed.cpp, which also run the
// per-axis comparison windows on the diagonal channels) against the SISO window engine on the
// same axes' diagonal channels.
quell::CompensationJob limited(quell::CompensationJob job) {
  job.lookahead = {quell::LookaheadMode::kLimited, 200, 100};
  return job;
}

void BM_Coupled_JointLimited(benchmark::State& state) {
  const quell::CompensationJob job = limited(hframe(static_cast<int>(state.range(0)), true));
  for (auto _ : state) benchmark::DoNotOptimize(quell::compensate(job));
  state.counters["samples"] = static_cast<double>(job.axes[0].desired.size());
}
BENCHMARK(BM_Coupled_JointLimited)->Arg(1)->Arg(2)->Arg(4)->Arg(16)->Unit(benchmark::kMillisecond);

void BM_Coupled_PerAxisLimited(benchmark::State& state) {
  const quell::CompensationJob job = limited(hframe(static_cast<int>(state.range(0)), false));
  for (auto _ : state) benchmark::DoNotOptimize(quell::compensate(job));
  state.counters["samples"] = static_cast<double>(job.axes[0].desired.size());
}
BENCHMARK(BM_Coupled_PerAxisLimited)
    ->Arg(1)
    ->Arg(2)
    ->Arg(4)
    ->Arg(16)
    ->Unit(benchmark::kMillisecond);

void BM_Coupled_JointLimitedVelocityLimit(benchmark::State& state) {
  quell::CompensationJob job = limited(hframe(static_cast<int>(state.range(0)), true));
  job.limits.command.velocity() = 180;
  for (auto _ : state) benchmark::DoNotOptimize(quell::compensate(job));
}
BENCHMARK(BM_Coupled_JointLimitedVelocityLimit)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
