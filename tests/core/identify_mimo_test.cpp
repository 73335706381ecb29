// Claim 11: a coupled group's MIMO modal plant identified from an FRF matrix. Expected values
// from tests/reference/mimo_frf_reference.py (numpy): the H-frame of tests/data/coupled, its
// exact FRF matrix, a 1 % noisy one and a Cramer-Rao bound on the frequencies.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "quell/error.hpp"
#include "quell/identify_mimo.hpp"
#include "quell/mimo.hpp"
#include "reference.hpp"

namespace quell {
namespace {

using testing::read_json;
using testing::to_matrix;

const nlohmann::json& reference() {
  static const nlohmann::json ref =
      read_json(std::string(QUELL_REFERENCE_DIR) + "/mimo_frf_reference.json");
  return ref;
}

FrfMatrixData frf_of(const nlohmann::json& j) {
  FrfMatrixData frf;
  frf.frequency_hz = j.at("frequency_hz").get<std::vector<double>>();
  const auto& re = j.at("real");
  const auto& im = j.at("imag");
  frf.response.resize(re.size());
  for (std::size_t i = 0; i < re.size(); ++i) {
    frf.response[i].resize(re[i].size());
    for (std::size_t c = 0; c < re[i].size(); ++c)
      for (std::size_t k = 0; k < re[i][c].size(); ++k)
        frf.response[i][c].emplace_back(re[i][c][k].get<double>(), im[i][c][k].get<double>());
  }
  return frf;
}

MimoStateSpaceModel hframe() {
  const nlohmann::json j = read_json(std::string(QUELL_TEST_DATA_DIR) + "/coupled/hframe_job.json");
  const auto& m = j.at("coupled")[0].at("plant").at("model");
  return {to_matrix(m.at("a")), to_matrix(m.at("b")), to_matrix(m.at("c")), to_matrix(m.at("d")),
          std::nullopt};
}

TEST(IdentifyMimo, ExactHFrameFrfGivesItsModesAndChannels) {
  const FrfMatrixData frf = frf_of(reference().at("exact"));
  const MimoModalFit fit = fit_mimo_modal_model(frf, {.modes = 3});
  ASSERT_EQ(fit.model.modes.size(), 3u);
  const auto f = reference().at("true_frequency_hz").get<std::vector<double>>();
  const auto zeta = reference().at("true_damping_ratio").get<std::vector<double>>();
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(fit.model.modes[k].frequency_hz, f[k], 1e-6 * f[k]) << "mode " << k;
    EXPECT_NEAR(fit.model.modes[k].damping_ratio, zeta[k], 1e-6 * zeta[k]) << "mode " << k;
    EXPECT_LT(fit.quality.rank_one_residual[k], 1e-6) << "an exact modal plant is rank 1";
  }
  ASSERT_EQ(fit.quality.per_channel.size(), 4u);
  for (const ChannelFitQuality& c : fit.quality.per_channel)
    EXPECT_LT(c.relative_rms_error, 1e-6) << c.output << "," << c.input;
  // The channels through the state-space realization (input_velocity_shape included: the
  // racking mode's input participation is complex) against the true plant's, on a grid that
  // is not the measurement's, relative to each channel's peak.
  const MimoModalModel& model = fit.model;
  validate(MimoPlantModel{model}, 2);
  const MimoSystem fitted = to_state_space(MimoPlantModel{model});
  const MimoSystem truth = to_state_space(MimoPlantModel{hframe()});
  for (int i = 0; i < 2; ++i) {
    for (int j = 0; j < 2; ++j) {
      double peak = 0, worst = 0;
      for (double hz = 0.5; hz < 150; hz *= 1.01) {
        const auto g = frequency_response(channel(truth, i, j), hz);
        peak = std::max(peak, std::abs(g));
        worst = std::max(worst, std::abs(frequency_response(channel(fitted, i, j), hz) - g));
        EXPECT_LT(std::abs(mimo_modal_response(model, hz)(i, j) -
                           frequency_response(channel(fitted, i, j), hz)),
                  1e-9 * (1 + std::abs(g)));
      }
      EXPECT_LT(worst, 1e-6 * peak) << "channel " << i << "," << j;
    }
  }
}

TEST(IdentifyMimo, NoisyFrfFrequenciesWithinTheScriptsBound) {
  const MimoModalFit fit = fit_mimo_modal_model(frf_of(reference().at("noisy")), {.modes = 3});
  ASSERT_EQ(fit.model.modes.size(), 3u);
  const auto f = reference().at("true_frequency_hz").get<std::vector<double>>();
  const auto bound = reference().at("noisy_frequency_bound_relative").get<std::vector<double>>();
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_LT(std::abs(fit.model.modes[k].frequency_hz - f[k]) / f[k], bound[k]) << "mode " << k;
  // 1 % noise per point: the fit's channel error is about that size, not far above it.
  EXPECT_LT(fit.quality.relative_rms_error, 0.02);
}

void expect_refused(const FrfMatrixData& frf, const std::string& field, const std::string& words,
                    int modes = 3) {
  try {
    fit_mimo_modal_model(frf, {.modes = modes});
    ADD_FAILURE() << "accepted; expected " << field;
  } catch (const InvalidInput& error) {
    EXPECT_EQ(error.field(), field) << error.what();
    EXPECT_NE(error.problem().find(words), std::string::npos) << error.what();
  }
}

TEST(IdentifyMimo, BadInputIsRefusedWithTheField) {
  const FrfMatrixData good = frf_of(reference().at("exact"));
  FrfMatrixData non_square = good;
  non_square.response[1].pop_back();
  expect_refused(non_square, "real[1]", "square");
  FrfMatrixData grid = good;
  grid.response[0][1].pop_back();
  expect_refused(grid, "real[0][1]", "one frequency grid");
  FrfMatrixData nan = good;
  nan.response[1][0][7] = {1.0, std::numeric_limits<double>::quiet_NaN()};
  expect_refused(nan, "imag[1][0][7]", "finite");
  FrfMatrixData order = good;
  order.frequency_hz[5] = order.frequency_hz[4];
  expect_refused(order, "frequency_hz[5]", "increase strictly");
  expect_refused(good, "modes", "1..", 0);
  FrfMatrixData few = good;
  few.frequency_hz.resize(5);
  for (auto& row : few.response)
    for (auto& h : row) h.resize(5);
  expect_refused(few, "frequency_hz", "at least 7");
}

}  // namespace
}  // namespace quell
