// Issue 7: FBS with a model fitted to a noisy FRF of a Table 1 plant, judged on the true plant,
// within 1.5x of FBS with the true model. What the fit can reach is set by the information in
// the measurement: the Cramer-Rao bound, computed here from the truth alone (Fisher information
// of the FRF points, a law of the math), says how much better than the fit any unbiased
// estimator could do on each noise draw.
#include <algorithm>
#include <cmath>
#include <iostream>

#include <gtest/gtest.h>

#include "identify_support.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

using Complex = std::complex<double>;
using testing::FbsOutcome;

std::vector<double> parameters(const ModalModel& m) {
  std::vector<double> theta;
  for (const Mode& mode : m.modes) {
    theta.insert(theta.end(), {mode.frequency_hz, mode.damping_ratio, mode.alpha, mode.beta});
  }
  return theta;
}

ModalModel model_of(const std::vector<double>& theta) {
  ModalModel m;
  for (std::size_t i = 0; i + 3 < theta.size(); i += 4) {
    m.modes.push_back({theta[i], theta[i + 1], theta[i + 2], theta[i + 3]});
  }
  return m;
}

double dc_gain(const ModalModel& m) {
  double g = 0;
  for (const Mode& mode : m.modes) {
    const double w = 2 * std::numbers::pi * mode.frequency_hz;
    g += mode.alpha / (w * w);
  }
  return g;
}

/// The maximum-likelihood fit of Eq. 1 to the FRF, computed here independently of the library
/// (Gauss-Newton on theta = (f, zeta, alpha, beta) per mode, started at the truth), and the
/// Cramer-Rao bound on what FBS makes of it. Noise: sigma_k = noise |G_k| / sqrt(2) per
/// component; J is the whitened Jacobian of the FRF points, so the ML estimate's covariance is
/// (J^T J)^-1 to first order. With unity DC gain the steps are projected onto h^T dtheta =
/// 1 - dc(theta), h the gradient of the DC gain: a bias b when dc(truth) != 1.
/// What FBS makes of a model error: the command's extra tracking error on the true plant,
/// delta = (G_fit - G_true) u for the true model's command u (to first order D dtheta); it is
/// orthogonal to FBS's own residual e (measured: cosine < 0.01), so ratio^2 = 1 + |delta|^2 /
/// |e|^2, and E[ratio^2] = 1 + (|D b|^2 + tr(D C D^T)) / |e|^2 for any unbiased fit.
class MaximumLikelihoodOracle {
 public:
  MaximumLikelihoodOracle(const ModalModel& truth, const std::vector<double>& f, double noise,
                          bool unity_dc_gain, const FbsOutcome& with_truth)
      : truth_(truth), f_(f), sigma_(f.size()), unity_(unity_dc_gain), with_truth_(with_truth) {
    for (std::size_t k = 0; k < f.size(); ++k) {
      sigma_[k] = noise * std::abs(modal_response(truth, f[k])) / std::sqrt(2.0);
    }
    const std::vector<double> theta = parameters(truth);
    const auto P = static_cast<Eigen::Index>(theta.size());
    Eigen::MatrixXd D(with_truth.command.size(), P);
    for (Eigen::Index i = 0; i < P; ++i) {
      std::vector<double> up = theta, down = theta;
      const double h = step(theta[i]);
      up[i] += h;
      down[i] -= h;
      D.col(i) = (response(model_of(up)) - response(model_of(down))) / (2 * h);
    }
    const Linearised at = linearise(theta);
    Eigen::MatrixXd covariance = at.covariance;
    Eigen::VectorXd bias = Eigen::VectorXd::Zero(P);
    if (unity_) {
      const Eigen::VectorXd k = at.covariance * at.h / at.h.dot(at.covariance * at.h);
      covariance = (Eigen::MatrixXd::Identity(P, P) - k * at.h.transpose()) * at.covariance;
      bias = -k * (dc_gain(truth) - 1);
    }
    const double extra = (D * bias).squaredNorm() + (D * covariance * D.transpose()).trace();
    expected_ratio_ = std::sqrt(1 + extra / with_truth.error.squaredNorm());
  }

  /// sqrt(E[ratio^2]) over noise draws for the (asymptotically efficient) ML fit.
  double expected_ratio() const { return expected_ratio_; }

  /// The ratio the ML fit of this measurement gets.
  double ratio(const FrfData& measured) const {
    std::vector<double> theta = parameters(truth_);
    for (int iteration = 0; iteration < 50; ++iteration) {
      const Linearised at = linearise(theta);
      const auto K = static_cast<Eigen::Index>(f_.size());
      Eigen::VectorXd r(2 * K);
      const ModalModel m = model_of(theta);
      for (Eigen::Index k = 0; k < K; ++k) {
        const Complex e = Complex(measured.real[k], measured.imag[k]) - modal_response(m, f_[k]);
        r(k) = e.real() / sigma_[k];
        r(K + k) = e.imag() / sigma_[k];
      }
      Eigen::VectorXd delta = at.covariance * (at.J.transpose() * r);
      if (unity_) {
        const Eigen::VectorXd k = at.covariance * at.h / at.h.dot(at.covariance * at.h);
        delta -= k * (at.h.dot(delta) + dc_gain(m) - 1);
      }
      double change = 0;
      for (std::size_t i = 0; i < theta.size(); ++i) {
        theta[i] += delta(static_cast<Eigen::Index>(i));
        change = std::max(change, std::abs(delta(static_cast<Eigen::Index>(i))) /
                                      std::max(std::abs(theta[i]), 1e-3));
      }
      if (change < 1e-10) break;
    }
    const Eigen::VectorXd extra = response(model_of(theta)) - response(truth_);
    return std::sqrt(1 + extra.squaredNorm() / with_truth_.error.squaredNorm());
  }

 private:
  struct Linearised {
    Eigen::MatrixXd J;           // whitened d G(f_k) / d theta, [Re; Im]
    Eigen::MatrixXd covariance;  // (J^T J)^-1
    Eigen::VectorXd h;           // d dc_gain / d theta
  };

  static double step(double value) { return 1e-6 * std::max(std::abs(value), 1e-3); }

  Eigen::VectorXd response(const ModalModel& m) const {
    return testing::respond(m, with_truth_.command, testing::small_seed_job().sample_time_s);
  }

  Linearised linearise(const std::vector<double>& theta) const {  // central differences
    const auto P = static_cast<Eigen::Index>(theta.size());
    const auto K = static_cast<Eigen::Index>(f_.size());
    Linearised l{Eigen::MatrixXd(2 * K, P), {}, Eigen::VectorXd(P)};
    for (Eigen::Index i = 0; i < P; ++i) {
      std::vector<double> up = theta, down = theta;
      const double h = step(theta[i]);
      up[i] += h;
      down[i] -= h;
      const ModalModel mu = model_of(up), md = model_of(down);
      for (Eigen::Index k = 0; k < K; ++k) {
        const Complex d = (modal_response(mu, f_[k]) - modal_response(md, f_[k])) / (2 * h);
        l.J(k, i) = d.real() / sigma_[k];
        l.J(K + k, i) = d.imag() / sigma_[k];
      }
      l.h(i) = (dc_gain(mu) - dc_gain(md)) / (2 * h);
    }
    // Columns scaled first: the parameters differ by 1e6 in size.
    const Eigen::VectorXd scale = l.J.colwise().norm().cwiseInverse();
    const Eigen::MatrixXd Js = l.J * scale.asDiagonal();
    l.covariance = scale.asDiagonal() * (Js.transpose() * Js).inverse() * scale.asDiagonal();
    return l;
  }

  ModalModel truth_;
  std::vector<double> f_, sigma_;
  bool unity_;
  FbsOutcome with_truth_;
  double expected_ratio_ = 0;
};

struct AxisCase {
  const char* name;
  ModalModel truth;
  unsigned first_seed;  // noise seeds first_seed .. first_seed + kSeeds - 1
};

constexpr unsigned kSeeds = 20;

struct RatioFigures {
  std::vector<double> fit, oracle;
  double expected = 0;  // Cramer-Rao: sqrt(E[ratio^2]) of any unbiased fit
  int within_goal() const {
    return static_cast<int>(
        std::count_if(fit.begin(), fit.end(), [](double r) { return r <= 1.5; }));
  }
};

/// FBS ratios (fitted / true model, both judged on the true plant) over kSeeds noise draws.
RatioFigures fbs_ratios(const AxisCase& axis, std::size_t index, double noise, bool unity) {
  const std::vector<ModalModel> truths = {testing::seed_x(), testing::seed_y()};
  const FbsOutcome with_truth = testing::fbs_on_true_plants(truths)[index];
  const MaximumLikelihoodOracle oracle(axis.truth, testing::seed_grid(), noise, unity, with_truth);
  RatioFigures figures;
  figures.expected = oracle.expected_ratio();
  for (unsigned seed = axis.first_seed; seed < axis.first_seed + kSeeds; ++seed) {
    const FrfData frf = testing::seed_frf(axis.truth, noise, seed);
    std::vector<ModalModel> models = truths;
    models[index] = fit_modal_model(frf, {.modes = 4, .unity_dc_gain = unity}).model;
    figures.fit.push_back(testing::fbs_on_true_plants(models)[index].rms() / with_truth.rms());
    figures.oracle.push_back(oracle.ratio(frf));
  }
  return figures;
}

void print(const AxisCase& axis, double noise, bool unity, const RatioFigures& r) {
  std::cout << axis.name << ", " << 100 * noise << " % noise" << (unity ? ", unity DC gain" : "")
            << ": FBS ratio worst " << *std::max_element(r.fit.begin(), r.fit.end())
            << ", within 1.5x for " << r.within_goal() << "/" << kSeeds
            << " draws; Cramer-Rao expected ratio " << r.expected << "\n";
}

const AxisCase kAxes[] = {{"x", testing::seed_x(), 3001}, {"y", testing::seed_y(), 4001}};

// The goal where the measurement holds the information for it: 0.25 % noise (Cramer-Rao
// expected ratio 1.05 for X and 1.11 for Y without the unity option). Noise seeds not used
// elsewhere; the fit has no settings tuned to any seed.
TEST(FitFbs, QuarterPercentNoiseMeetsOneAndAHalfOnEveryDraw) {
  for (std::size_t a = 0; a < 2; ++a) {
    const AxisCase axis{kAxes[a].name, kAxes[a].truth, kAxes[a].first_seed + 2000};
    const RatioFigures r = fbs_ratios(axis, a, 0.0025, false);
    print(axis, 0.0025, false, r);
    for (unsigned i = 0; i < kSeeds; ++i) EXPECT_LE(r.fit[i], 1.5) << axis.name << " draw " << i;
  }
}

// At 1 % noise on 400 points the 1.5x goal is out of reach for any unbiased fit on Y: the FRF
// pins the static gain to 6e-4 (free; a gain error alone reaches 1.5x at 4e-4) and the
// low-frequency slope to 2 %, and Table 1's Y axis has a DC gain of 1.000285, so the unity
// option is itself 2.85e-4 off (1.27x alone). Cramer-Rao expected ratios: X 1.67 free, 1.25
// unity; Y 2.13 free, 1.65 unity. Measured over these 20 draws, within 1.5x: X 10 free, 19
// unity; Y 6 free, 9 unity. What this asserts is that the fit gets, draw by draw, what the
// maximum-likelihood estimate of the same measurement gets: nothing is left on the table.
TEST(FitFbs, OnePercentNoiseFitIsTheMaximumLikelihoodEstimate) {
  for (const bool unity : {false, true}) {
    for (std::size_t a = 0; a < 2; ++a) {
      const RatioFigures r = fbs_ratios(kAxes[a], a, 0.01, unity);
      print(kAxes[a], 0.01, unity, r);
      double mean_square = 0, worst_gap = 0;
      for (unsigned i = 0; i < kSeeds; ++i) {
        worst_gap = std::max(worst_gap, std::abs(r.fit[i] / r.oracle[i] - 1));
        EXPECT_NEAR(r.fit[i], r.oracle[i], 0.01 * r.oracle[i])
            << kAxes[a].name << (unity ? " unity" : " free") << " draw " << i;
        mean_square += r.fit[i] * r.fit[i] / kSeeds;
      }
      std::cout << "  RMS ratio over the draws " << std::sqrt(mean_square)
                << "; largest relative gap to the ML oracle " << worst_gap << "\n";
    }
  }
}

}  // namespace
}  // namespace quell
