// Plant identification: a 4-mode fit of Eq. 1 on 400 log-spaced points (issue 7: <= 50 ms),
// the seed's Table 1 X axis with 1 % complex noise; and the Welch H1 estimate of a 120 s record.
#include <cmath>
#include <random>
#include <string>

#include <benchmark/benchmark.h>

#include "quell/identify.hpp"
#include "test_plants.hpp"

namespace {

quell::FrfData noisy_seed_frf(int points) {
  std::mt19937 rng(2024);
  std::normal_distribution<double> normal(0.0, 1.0);
  quell::FrfData frf;
  const quell::ModalModel truth = quell::testing::seed_x();
  for (int i = 0; i < points; ++i) {
    const double f = std::pow(200.0, i / (points - 1.0));  // 1..200 Hz
    std::complex<double> g = quell::modal_response(truth, f);
    g += 0.01 * std::abs(g) * std::complex<double>(normal(rng), normal(rng)) / std::sqrt(2.0);
    frf.frequency_hz.push_back(f);
    frf.real.push_back(g.real());
    frf.imag.push_back(g.imag());
  }
  return frf;
}

void BM_FitFourModes400Points(benchmark::State& state) {
  const quell::FrfData frf = noisy_seed_frf(400);
  const quell::FitOptions options{
      .modes = 4, .unity_dc_gain = state.range(1) != 0, .refine = state.range(0) != 0};
  for (auto _ : state) {
    quell::ModalFit fit = quell::fit_modal_model(frf, options);
    benchmark::DoNotOptimize(fit);
  }
  state.SetLabel(
      std::string(options.refine ? "vector fitting + ML refinement" : "vector fitting only") +
      (options.unity_dc_gain ? ", unity DC gain" : ""));
}
BENCHMARK(BM_FitFourModes400Points)
    ->Args({1, 0})
    ->Args({0, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);

void BM_EstimateH1(benchmark::State& state) {
  std::mt19937 rng(1);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> u(120'000), y(120'000);
  for (std::size_t k = 0; k < u.size(); ++k) {
    u[k] = normal(rng);
    y[k] = k > 0 ? 0.9 * y[k - 1] + 0.1 * u[k - 1] : 0;
  }
  for (auto _ : state) {
    quell::FrfData frf = quell::estimate_frf_h1(u, y, 1e-3, 8192);
    benchmark::DoNotOptimize(frf);
  }
}
BENCHMARK(BM_EstimateH1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
