// Plant identification: vector fitting of Eq. 1 to FRFs, the Welch H1 estimate, and what a
// fitted model is worth to FBS. The true plants are the seed's Table 1 (tests/test_plants.hpp);
// every noisy case is seeded and prints its figures (the README quotes them).
#include <algorithm>
#include <cmath>
#include <iostream>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "identify_support.hpp"
#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/identify.hpp"
#include "quell/job.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

using std::numbers::pi;
using Complex = std::complex<double>;

using testing::fbs_error_on_true_plants;
using testing::log_spaced;
using testing::relative_rms_vs_truth;
using testing::seed_frf;
using testing::synthetic_frf;

void expect_same_mode(const Mode& got, const Mode& want, double rel, const std::string& what) {
  EXPECT_NEAR(got.frequency_hz, want.frequency_hz, rel * want.frequency_hz) << what;
  EXPECT_NEAR(got.damping_ratio, want.damping_ratio, rel * want.damping_ratio) << what;
  EXPECT_NEAR(got.alpha, want.alpha, rel * std::abs(want.alpha)) << what;
  EXPECT_NEAR(got.beta, want.beta, rel * std::abs(want.alpha) / (2 * pi * want.frequency_hz))
      << what;  // beta s is compared at s = j w, against alpha
}

TEST(FitOptions, DefaultsAreValidOnceModesAreGiven) {
  const FrfData frf = seed_frf(testing::seed_x(), 0, 1);
  FitOptions options;
  EXPECT_THROW(validate(frf, options), InvalidInput);  // modes has no default
  options.modes = 4;
  EXPECT_NO_THROW(validate(frf, options));
}

TEST(FitModal, NoiseFreeSingleModeIsRecovered) {
  const ModalModel truth = testing::single_mode(20, 0.05);
  const ModalFit fit = fit_modal_model(seed_frf(truth, 0, 1), {.modes = 1});
  ASSERT_EQ(fit.model.modes.size(), 1u);
  expect_same_mode(fit.model.modes[0], truth.modes[0], 1e-9, "single mode");
  EXPECT_LE(fit.quality.relative_rms_error, 1e-10);
  EXPECT_TRUE(fit.quality.converged);
}

// Closely spaced modes: the seed's X axis has 42.53 Hz (zeta 0.029) and 42.60 Hz (zeta 0.007),
// 0.07 Hz apart where the grid spacing is 0.57 Hz. Without noise both come back exactly.
TEST(FitModal, NoiseFreeSeedPlantsAreRecoveredModeByMode) {
  for (const auto& [name, truth] :
       {std::pair{"x", testing::seed_x()}, std::pair{"y", testing::seed_y()}}) {
    const ModalFit fit = fit_modal_model(seed_frf(truth, 0, 1), {.modes = 4});
    ASSERT_EQ(fit.model.modes.size(), 4u) << name;
    for (std::size_t i = 0; i < 4; ++i) {
      expect_same_mode(fit.model.modes[i], truth.modes[i], 1e-6,
                       std::string(name) + " mode " + std::to_string(i));
    }
    EXPECT_LE(fit.quality.relative_rms_error, 1e-9) << name;
    EXPECT_NEAR(fit.quality.dc_gain, 1.0, 1e-3) << name;  // Table 1 rounds to unity DC gain
  }
}

// Two modes 0.1 % apart (42.50 / 42.54 Hz, 0.6 of the grid spacing there), both lightly damped:
// without noise both come back exactly; with 1 % noise the response is still right.
TEST(FitModal, ClosePairSeparatedByLessThanTheGridSpacing) {
  const double w1 = 2 * pi * 42.50, w2 = 2 * pi * 42.54;
  const ModalModel truth{{{42.50, 0.004, 0.6 * w1 * w1, 0.0}, {42.54, 0.003, 0.4 * w2 * w2, 0.0}}};
  const std::vector<double> f = log_spaced(30, 60, 400);
  const ModalFit exact = fit_modal_model(synthetic_frf(truth, f, 0, 1), {.modes = 2});
  ASSERT_EQ(exact.model.modes.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    expect_same_mode(exact.model.modes[i], truth.modes[i], 1e-6, "close pair " + std::to_string(i));
  }
  const ModalFit noisy = fit_modal_model(synthetic_frf(truth, f, 0.01, 7), {.modes = 2});
  ASSERT_EQ(noisy.model.modes.size(), 2u);
  const double error = relative_rms_vs_truth(noisy.model, truth, 30, 60, 2000);
  std::cout << "close pair, 1 % noise: " << noisy.model.modes[0].frequency_hz << " / "
            << noisy.model.modes[1].frequency_hz << " Hz, error vs truth " << error << "\n";
  EXPECT_LE(error, 0.01);
  EXPECT_NEAR(noisy.model.modes[0].frequency_hz, 42.50, 0.05);
  EXPECT_NEAR(noisy.model.modes[1].frequency_hz, 42.54, 0.05);
}

// Issue 7: 1 % complex noise, 400 log-spaced points over 1..200 Hz, 4 modes: the fitted FRF is
// within 3 % of the true one over 10..100 Hz, on the grid and between its points. Seeded
// property test over 20 noise realisations per axis.
TEST(FitModal, SeedPlantsWithOnePercentNoiseFitWithinThreePercent) {
  for (const auto& [name, truth] :
       {std::pair{"x", testing::seed_x()}, std::pair{"y", testing::seed_y()}}) {
    double worst = 0;
    for (unsigned seed = 1; seed <= 20; ++seed) {
      const ModalFit fit = fit_modal_model(seed_frf(truth, 0.01, seed), {.modes = 4});
      ASSERT_EQ(fit.model.modes.size(), 4u);
      EXPECT_NO_THROW(quell::validate(PlantModel{fit.model})) << name << " seed " << seed;
      const double grid = relative_rms_vs_truth(fit.model, truth, log_spaced(1, 200, 400), 10, 100);
      const double dense = relative_rms_vs_truth(fit.model, truth, 10, 100, 5000);
      const std::string reproduce = std::string(name) + " seed " + std::to_string(seed) +
                                    ": fit_modal_model(seed_frf(seed_" + name + "(), 0.01, " +
                                    std::to_string(seed) + "), {.modes = 4})";
      EXPECT_LE(grid, 0.03) << reproduce;
      EXPECT_LE(dense, 0.03) << reproduce;
      worst = std::max({worst, grid, dense});
    }
    std::cout << "seed " << name << ", 1 % noise: worst FRF error vs truth (10-100 Hz) over 20 "
              << "noise seeds " << worst << "\n";
  }
}

TEST(FitModal, UnityDcGainIsAConstraint) {
  const ModalFit free_fit = fit_modal_model(seed_frf(testing::seed_y(), 0.01, 3), {.modes = 4});
  const ModalFit unity =
      fit_modal_model(seed_frf(testing::seed_y(), 0.01, 3), {.modes = 4, .unity_dc_gain = true});
  EXPECT_NEAR(unity.quality.dc_gain, 1.0, 1e-12);
  EXPECT_NEAR(analyze(to_state_space(unity.model)).dc_gain, 1.0, 1e-9);
  EXPECT_GT(std::abs(free_fit.quality.dc_gain - 1.0), 1e-9);  // noise moves the free one
  EXPECT_LE(unity.quality.relative_rms_error, 1.05 * free_fit.quality.relative_rms_error + 1e-3);
}

TEST(FitModal, BandRestrictsThePointsFittedAndJudged) {
  FrfData frf = seed_frf(testing::seed_x(), 0.01, 4);
  frf.band_hz = {10.0, 100.0};
  const ModalFit fit = fit_modal_model(frf, {.modes = 4});
  EXPECT_GE(fit.quality.band_hz.first, 10.0);
  EXPECT_LE(fit.quality.band_hz.second, 100.0);
  int inside = 0;
  for (double f : frf.frequency_hz) inside += (f >= 10 && f <= 100);
  EXPECT_EQ(fit.quality.points, inside);
  EXPECT_LE(relative_rms_vs_truth(fit.model, testing::seed_x(), 10, 100, 2000), 0.03);
}

TEST(FitModal, TooFewModesStillGivesAStableModelAndPerModeFigures) {
  const ModalFit fit = fit_modal_model(seed_frf(testing::seed_x(), 0.01, 5), {.modes = 2});
  ASSERT_EQ(fit.model.modes.size(), 2u);
  EXPECT_NO_THROW(quell::validate(PlantModel{fit.model}));
  ASSERT_EQ(fit.quality.per_mode.size(), 2u);
  for (const ModeFitQuality& m : fit.quality.per_mode) {
    EXPECT_GE(m.points, 3);
    EXPECT_LE(m.band_hz.first, m.band_hz.second);
    EXPECT_TRUE(std::isfinite(m.relative_rms_error));
  }
  EXPECT_GT(fit.quality.relative_rms_error, 0.03);  // four modes do not fit in two
}

TEST(FitModal, OverdampedModeComesBackFromRealPoles) {
  // zeta = 1.6: two real poles; the fit pairs them into one mode of Eq. 1.
  const double w = 2 * pi * 15;
  const ModalModel truth{{{15.0, 1.6, w * w, 20.0}}};
  const ModalFit fit = fit_modal_model(seed_frf(truth, 0, 1), {.modes = 1});
  ASSERT_EQ(fit.model.modes.size(), 1u);
  expect_same_mode(fit.model.modes[0], truth.modes[0], 1e-7, "overdamped");
}

TEST(FitModal, UserWeightsDecideWhatIsFitted) {
  // Zero weight outside 10..60 Hz gives the same fit as a band of 10..60 Hz with equal weights.
  FrfData weighted = seed_frf(testing::seed_y(), 0.01, 6);
  FrfData banded = weighted;
  for (std::size_t k = 0; k < weighted.frequency_hz.size(); ++k) {
    const double f = weighted.frequency_hz[k];
    weighted.weights.push_back(f >= 10 && f <= 60 ? 1.0 : 0.0);
    banded.weights.push_back(1.0);
  }
  banded.band_hz = {10.0, 60.0};
  const ModalFit a = fit_modal_model(weighted, {.modes = 4});
  const ModalFit b = fit_modal_model(banded, {.modes = 4});
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(a.model.modes[i].frequency_hz, b.model.modes[i].frequency_hz, 1e-9);
  }
}

// --- validation: one test per rule, checking the field -------------------------------------

void expect_invalid(const FrfData& frf, const FitOptions& options, const std::string& field,
                    const std::string& fragment) {
  try {
    fit_modal_model(frf, options);
    ADD_FAILURE() << "accepted; expected an error on " << field;
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

FrfData small_frf() {
  return seed_frf(testing::single_mode(20, 0.05), 0, 1);
}

TEST(ValidateFrf, NonMonotonicFrequencies) {
  FrfData frf = small_frf();
  frf.frequency_hz[5] = frf.frequency_hz[4];
  expect_invalid(frf, {.modes = 1}, "frequency_hz[5]", "must be greater than frequency_hz[4]");
}

TEST(ValidateFrf, NonPositiveFrequency) {
  FrfData frf = small_frf();
  frf.frequency_hz[0] = 0;
  expect_invalid(frf, {.modes = 1}, "frequency_hz[0]", "must be > 0 Hz");
}

TEST(ValidateFrf, NotFiniteValues) {
  FrfData frf = small_frf();
  frf.imag[12] = std::nan("");
  expect_invalid(frf, {.modes = 1}, "imag[12]", "finite");
  frf = small_frf();
  frf.frequency_hz[3] = INFINITY;
  expect_invalid(frf, {.modes = 1}, "frequency_hz[3]", "finite");
}

TEST(ValidateFrf, MismatchedLengths) {
  FrfData frf = small_frf();
  frf.real.pop_back();
  expect_invalid(frf, {.modes = 1}, "real", "has 399 entries, frequency_hz has 400");
  frf = small_frf();
  frf.weights.assign(3, 1.0);
  expect_invalid(frf, {.modes = 1}, "weights", "has 3 entries");
}

TEST(ValidateFrf, EmptyMeasurement) {
  expect_invalid(FrfData{}, {.modes = 1}, "frequency_hz", "must not be empty");
}

TEST(ValidateFrf, NegativeWeight) {
  FrfData frf = small_frf();
  frf.weights.assign(frf.frequency_hz.size(), 1.0);
  frf.weights[7] = -1;
  expect_invalid(frf, {.modes = 1}, "weights[7]", "must be >= 0");
}

TEST(ValidateFrf, TooFewPointsForTheModes) {
  FrfData frf = small_frf();
  frf.band_hz = {19.0, 21.0};  // 6 points
  expect_invalid(frf, {.modes = 4}, "modes", "fitting 4 mode(s) takes at least 9 measured points");
}

TEST(ValidateFrf, EmptyBand) {
  FrfData frf = small_frf();
  frf.band_hz = {300.0, 400.0};
  expect_invalid(frf, {.modes = 1}, "band_hz", "contains no measured point");
  frf.band_hz = {50.0, 20.0};
  expect_invalid(frf, {.modes = 1}, "band_hz", "0 <= low < high");
}

TEST(ValidateFrf, ModesOutOfRange) {
  expect_invalid(small_frf(), {.modes = 0}, "modes", "must be in 1..50");
  expect_invalid(small_frf(), {.modes = 51}, "modes", "must be in 1..50");
}

TEST(ValidateFrf, ZeroResponse) {
  FrfData frf = small_frf();
  std::fill(frf.real.begin(), frf.real.end(), 0.0);
  std::fill(frf.imag.begin(), frf.imag.end(), 0.0);
  expect_invalid(frf, {.modes = 1}, "real", "zero everywhere");
}

// --- H1 estimate from records ----------------------------------------------------------------

std::vector<double> white_noise(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<double> x(n);
  for (double& v : x) v = normal(rng);
  return x;
}

TEST(EstimateH1, StaticGainAndOneSampleDelayAreExact) {
  const std::vector<double> x = white_noise(4096, 1);
  std::vector<double> gain(x.size()), delay(x.size(), 0.0);
  for (std::size_t k = 0; k < x.size(); ++k) gain[k] = -2.5 * x[k];
  for (std::size_t k = 1; k < x.size(); ++k) delay[k] = x[k - 1];
  const double ts = 1e-3;
  const H1Options raw;
  const FrfData g = estimate_frf_h1(x, gain, ts, 256, raw);
  ASSERT_EQ(g.frequency_hz.size(), 128u);
  EXPECT_NEAR(g.frequency_hz.front(), 1 / (256 * ts), 1e-12);
  EXPECT_NEAR(g.frequency_hz.back(), 0.5 / ts, 1e-9);
  for (std::size_t k = 0; k < g.frequency_hz.size(); ++k) {
    EXPECT_NEAR(g.real[k], -2.5, 1e-10);
    EXPECT_NEAR(g.imag[k], 0, 1e-10);
    EXPECT_NEAR(g.coherence[k], 1, 1e-10);
  }
  // A delay is exact only up to the segment edges (one sample of 256 leaks): 1 % agreement.
  const FrfData d = estimate_frf_h1(x, delay, ts, 256, raw);
  for (std::size_t k = 0; k < d.frequency_hz.size(); ++k) {
    const Complex want = std::polar(1.0, -2 * pi * d.frequency_hz[k] * ts);
    EXPECT_LE(std::abs(Complex(d.real[k], d.imag[k]) - want), 0.02) << d.frequency_hz[k];
  }
}

TEST(EstimateH1, ValidationNamesTheField) {
  const std::vector<double> x = white_noise(1000, 2);
  auto expect_h1_invalid = [](auto&& call, const std::string& field) {
    try {
      call();
      ADD_FAILURE() << "accepted; expected an error on " << field;
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  std::vector<double> y = x;
  y[17] = std::nan("");
  expect_h1_invalid([&] { estimate_frf_h1(x, y, 1e-3, 128); }, "output[17]");
  expect_h1_invalid([&] { estimate_frf_h1(x, std::vector<double>(999), 1e-3, 128); }, "output");
  expect_h1_invalid([&] { estimate_frf_h1({}, {}, 1e-3, 128); }, "input");
  expect_h1_invalid([&] { estimate_frf_h1(x, x, 0, 128); }, "sample_time_s");
  expect_h1_invalid([&] { estimate_frf_h1(x, x, 1e-3, 100); }, "segment_length");
  expect_h1_invalid([&] { estimate_frf_h1(x, x, 1e-3, 2048); }, "segment_length");
  expect_h1_invalid([&] { estimate_frf_h1(std::vector<double>(1000, 1.0), x, 1e-3, 128); },
                    "input");
  EXPECT_EQ(default_segment_length(1000), 128);
  EXPECT_EQ(default_segment_length(120000), 16384);
}

/// A record of white noise through `truth` (exact ZOH, Ts) with sensor noise of `sensor` times
/// the output's RMS: (input, measured output).
std::pair<std::vector<double>, std::vector<double>> excitation_record(const ModalModel& truth,
                                                                      double ts, std::size_t n,
                                                                      double sensor,
                                                                      unsigned seed) {
  std::vector<double> u = white_noise(n, seed);
  const LinearSystem g = discretize_zoh(to_state_space(truth), ts);
  const Eigen::VectorXd y = simulate(g, Eigen::Map<const Eigen::VectorXd>(u.data(), n));
  const double y_rms = std::sqrt(y.squaredNorm() / static_cast<double>(n));
  const std::vector<double> noise = white_noise(n, seed + 1);
  std::vector<double> measured(n);
  for (std::size_t k = 0; k < n; ++k) measured[k] = y(k) + sensor * y_rms * noise[k];
  return {std::move(u), std::move(measured)};
}

// Issue 7, io_data: white noise through a Table 1 plant (exact ZOH) for 120 s at 1 kHz, sensor
// noise of 0.2 % of the output's RMS (54 dB), the service's defaults (segment length
// default_segment_length = 16384, i.e. 0.061 Hz bins; 50 % overlap), fit in z over 1..200 Hz.
// Three records per axis.
TEST(EstimateH1, NoiseExcitationThroughSeedPlantsRecoversThem) {
  const double ts = 1e-3;
  const std::size_t n = 120'000;  // 120 s of excitation
  const std::vector<ModalModel> truths = {testing::seed_x(), testing::seed_y()};
  const std::vector<double> with_truth = fbs_error_on_true_plants(truths);
  for (unsigned record = 0; record < 3; ++record) {
    std::vector<ModalModel> fitted;
    for (std::size_t a = 0; a < 2; ++a) {
      const auto [u, y] = excitation_record(truths[a], ts, n, 0.002, 100 + 10 * record + 2 * a);
      FrfData frf = estimate_frf_h1(u, y, ts, default_segment_length(n));
      frf.band_hz = {1.0, 200.0};
      const ModalFit fit = fit_modal_model(frf, {.modes = 4});
      const double error = relative_rms_vs_truth(fit.model, truths[a], 10, 100, 2000);
      double min_coherence = 1;
      for (double gamma2 : frf.coherence) min_coherence = std::min(min_coherence, gamma2);
      std::cout << "io_data "
                << "xy"[a] << " record " << record << ": fit vs H1 "
                << fit.quality.relative_rms_error << ", vs truth (10-100 Hz) " << error
                << ", points " << fit.quality.points << ", min coherence " << min_coherence << "\n";
      EXPECT_LE(error, 0.03) << "xy"[a] << " record " << record;
      fitted.push_back(fit.model);
    }
    const std::vector<double> with_fit = fbs_error_on_true_plants(fitted);
    for (std::size_t a = 0; a < 2; ++a) {
      const double ratio = with_fit[a] / with_truth[a];
      std::cout << "io_data "
                << "xy"[a] << " record " << record << ": FBS ratio " << ratio << "\n";
      EXPECT_LE(ratio, 1.5) << "xy"[a] << " record " << record;
    }
  }
}

// Why a fit can be far from its H1 estimate yet right: with random excitation, a segment's
// output holds the response to input before it (leakage) and the Hann window smooths the
// peak; the estimate's error at a resonance is then a bias that falls about in proportion to
// the bin width over the half-power band (here 2 zeta f = 2.5 Hz; measured: it halves when the
// segment doubles). Noise-free, 25 Hz, zeta 0.05 (the integration
// test's plant, whose 8192-sample record gives the fit 5 % from its H1 estimate), 65536
// samples at 1 kHz so that the averages leave mostly the bias. The coherence drops where the
// bias is, so the fit's coherence weights discount it: the model stays close to the truth.
TEST(EstimateH1, WindowBiasAtAResonanceIsTheEstimatesNotTheFits) {
  const double ts = 1e-3;
  const ModalModel truth = testing::single_mode(25, 0.05);
  const LinearSystem zoh = discretize_zoh(to_state_space(truth), ts);
  const auto [u, y] = excitation_record(truth, ts, 65536, 0.0, 7);
  double previous_bias = 0;
  for (const int length : {1024, 2048, 4096}) {
    const FrfData frf = estimate_frf_h1(u, y, ts, length);
    // The estimate's error at the bin nearest the resonance.
    std::size_t peak = 0;
    for (std::size_t k = 0; k < frf.frequency_hz.size(); ++k) {
      if (std::abs(frf.frequency_hz[k] - 25) < std::abs(frf.frequency_hz[peak] - 25)) peak = k;
    }
    const Complex want = frequency_response(zoh, frf.frequency_hz[peak]);
    const double bias = std::abs(Complex(frf.real[peak], frf.imag[peak]) - want) / std::abs(want);
    const ModalFit fit = fit_modal_model(frf, {.modes = 1});
    const double error = relative_rms_vs_truth(fit.model, truth, 1, 500, 2000);
    std::cout << "segment " << length << ": H1 error at the peak " << bias << ", fit vs H1 "
              << fit.quality.relative_rms_error << ", fit vs truth " << error << ", beta "
              << fit.model.modes[0].beta << "\n";
    EXPECT_LE(error, 0.01) << length;
    EXPECT_LT(error, fit.quality.relative_rms_error) << length;
    if (previous_bias > 0) {
      EXPECT_LT(bias, 0.6 * previous_bias) << length;
    }
    previous_bias = bias;
  }
}

}  // namespace
}  // namespace quell
