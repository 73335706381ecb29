// fit_modal_model: the measurement as a fitting problem, vector fitting, refinement, and the
// conversion of poles and residues to the modes of Eq. 1.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "identify_detail.hpp"

namespace quell {
namespace detail {
namespace {

// A continuous 2-state block x' = A x + B u, y = C x as one mode of Eq. 1:
// C adj(sI - A) B = s (C B) + C (A - tr(A) I) B, det(sI - A) = s^2 - tr(A) s + det(A).
Mode mode_of_block(const Eigen::Matrix2d& A, const Eigen::Vector2d& B,
                   const Eigen::RowVector2d& C) {
  const double wn = std::sqrt(A.determinant());
  return {.frequency_hz = wn / (2 * std::numbers::pi),
          .damping_ratio = -A.trace() / (2 * wn),
          .alpha = C * (A - A.trace() * Eigen::Matrix2d::Identity()) * B,
          .beta = C * B};
}

}  // namespace

ModalModel to_modal(const Poles& poles, const Eigen::VectorXd& c, const Problem& p) {
  // Each pole (pair) as a real state-space block in SI units, continuous time:
  // pair a, r = c_1 + j c_2: A = [[Re a, Im a], [-Im a, Re a]], B = [2, 0]^T, C = [c_1, c_2].
  // Sampled data: the block is discrete; its continuous counterpart under a zero-order hold has
  // A_c = log(A_d) / Ts (the same block form, for p = log(a) / Ts), B_c = (A_d - I)^-1 A_c B_d.
  ModalModel model;
  std::vector<std::pair<double, double>> real_poles;  // continuous (pole, residue), SI
  Eigen::Index col = 0;
  for (const Complex& a : poles) {
    if (!is_pair(a)) {
      const double r = c(col);
      col += 1;
      if (!p.discrete) {
        real_poles.emplace_back(a.real() * p.omega0, r * p.omega0);
      } else {
        const double pc = std::log(a.real()) / p.sample_time_s;
        real_poles.emplace_back(pc, r * pc / (a.real() - 1));
      }
      continue;
    }
    const Complex pole = p.discrete ? std::log(a) / p.sample_time_s : a * p.omega0;
    Eigen::Matrix2d A;
    A << pole.real(), pole.imag(), -pole.imag(), pole.real();
    Eigen::Vector2d B(2, 0);
    Eigen::RowVector2d C(c(col), c(col + 1));
    col += 2;
    if (p.discrete) {
      Eigen::Matrix2d Ad;
      Ad << a.real(), a.imag(), -a.imag(), a.real();
      B = (Ad - Eigen::Matrix2d::Identity()).inverse() * A * B;
    } else {
      C *= p.omega0;  // r / (s/w0 - a) = (r w0) / (s - a w0)
    }
    model.modes.push_back(mode_of_block(A, B, C));
  }
  // Real poles pair up (their count is even) into overdamped modes:
  // r1/(s - p1) + r2/(s - p2) = ((r1 + r2) s - (r1 p2 + r2 p1)) / (s^2 - (p1 + p2) s + p1 p2).
  std::sort(real_poles.begin(), real_poles.end());
  for (std::size_t i = 0; i + 1 < real_poles.size(); i += 2) {
    const auto [p1, r1] = real_poles[i];
    const auto [p2, r2] = real_poles[i + 1];
    const double wn = std::sqrt(p1 * p2);
    model.modes.push_back({.frequency_hz = wn / (2 * std::numbers::pi),
                           .damping_ratio = -(p1 + p2) / (2 * wn),
                           .alpha = -(r1 * p2 + r2 * p1),
                           .beta = r1 + r2});
  }
  std::sort(model.modes.begin(), model.modes.end(),
            [](const Mode& x, const Mode& y) { return x.frequency_hz < y.frequency_hz; });
  return model;
}

}  // namespace detail

std::complex<double> modal_response(const ModalModel& model, double frequency_hz) {
  const std::complex<double> s(0, 2 * std::numbers::pi * frequency_hz);
  std::complex<double> g = 0;
  for (const Mode& m : model.modes) {
    const double w = 2 * std::numbers::pi * m.frequency_hz;
    g += (m.alpha + m.beta * s) / (s * s + 2 * m.damping_ratio * w * s + w * w);
  }
  return g;
}

ModalFit fit_modal_model(const FrfData& frf, const FitOptions& options) {
  using detail::Complex;
  validate(frf, options);
  const detail::BandData band = detail::select_band(frf);
  const std::size_t K = band.frequency_hz.size();

  detail::Problem p;
  p.discrete = frf.sample_time_s.has_value();
  p.sample_time_s = frf.sample_time_s.value_or(0);
  // Continuous data are scaled by the band's geometric mean frequency, so that poles and
  // points are O(1) whatever the units (conditioning of the relocation's eigenproblem).
  p.omega0 = 2 * std::numbers::pi * std::sqrt(band.frequency_hz.front() * band.frequency_hz.back());
  p.x.resize(K);
  p.g.resize(static_cast<Eigen::Index>(K));
  p.w.resize(static_cast<Eigen::Index>(K));
  for (std::size_t k = 0; k < K; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    const double omega = 2 * std::numbers::pi * band.frequency_hz[k];
    p.x[k] = p.discrete ? std::polar(1.0, omega * p.sample_time_s) : Complex(0, omega / p.omega0);
    p.g(i) = band.value[k];
    p.w(i) = band.weight[k];
  }

  ModalFit fit;
  detail::Poles poles =
      detail::relocate_poles(p, options, fit.quality.iterations, fit.quality.converged);
  Eigen::VectorXd c = detail::fit_residues(poles, p, options.unity_dc_gain);
  int refinement_steps = 0;
  if (options.refine) {
    if (frf.weights.empty()) {
      // Default relative weights: 1 / |G| of the model rather than of the noisy measurement,
      // whose own noise would bias the fit towards smaller magnitudes (by ~ the noise variance).
      const Eigen::VectorXcd model_g = detail::basis(poles, p.x) * c.cast<Complex>();
      const double floor = 1e-9 * model_g.cwiseAbs().maxCoeff();
      for (Eigen::Index k = 0; k < p.w.size(); ++k) {
        p.w(k) = 1 / std::max(std::abs(model_g(k)), floor);
      }
      c = detail::fit_residues(poles, p, options.unity_dc_gain);
    }
    const auto step_progress = [&](double f) {
      if (options.progress) options.progress(0.5 + 0.45 * f);
    };
    refinement_steps = detail::refine(poles, c, p, options.unity_dc_gain, step_progress);
  }
  fit.model = detail::to_modal(poles, c, p);

  std::vector<Complex> fitted(K);
  if (p.discrete) {
    const LinearSystem g = discretize_zoh(to_state_space(fit.model), p.sample_time_s);
    for (std::size_t k = 0; k < K; ++k) fitted[k] = frequency_response(g, band.frequency_hz[k]);
  } else {
    for (std::size_t k = 0; k < K; ++k) fitted[k] = modal_response(fit.model, band.frequency_hz[k]);
  }
  const FitQuality relocation = fit.quality;
  fit.quality = detail::assess_fit(fit.model, band, fitted);
  fit.quality.iterations = relocation.iterations;
  fit.quality.converged = relocation.converged;
  fit.quality.refinement_steps = refinement_steps;
  if (options.progress) options.progress(1.0);
  return fit;
}

}  // namespace quell
