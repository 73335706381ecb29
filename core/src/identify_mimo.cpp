// MIMO identification: shared poles by stacked vector fitting, residue matrices by linear least
// squares, rank-1 mode shapes by SVD (identify_mimo.hpp).
//
// Stacked relocation (Gustavsen and Semlyen 1999, sec. 6, with the QR reduction of the "fast"
// variant): every channel c has its own residues c_c but shares sigma's c~ and d~. The QR of
// each channel's rows [w phi, -w H_c (phi, 1)] leaves R22 (N + 1 columns) acting on (c~, d~)
// alone; the R22 blocks of all channels and the relaxation row are solved together.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "identify_detail.hpp"
#include "quell/error.hpp"
#include "quell/identify_mimo.hpp"

namespace quell {
namespace {

using detail::Complex;
using detail::Poles;
using detail::Problem;

std::string channel_name(const char* part, std::size_t i, std::size_t j) {
  return indexed(indexed(part, i), j);
}

// One problem per channel (row-major), all on the same working variable x = s / w0.
std::vector<Problem> channel_problems(const FrfMatrixData& frf) {
  const std::size_t K = frf.frequency_hz.size();
  const double omega0 =
      2 * std::numbers::pi * std::sqrt(frf.frequency_hz.front() * frf.frequency_hz.back());
  double largest = 0;
  for (const auto& row : frf.response)
    for (const auto& h : row)
      for (const Complex& value : h) largest = std::max(largest, std::abs(value));
  std::vector<Problem> problems;
  for (const auto& row : frf.response) {
    for (const auto& h : row) {
      Problem p;
      p.omega0 = omega0;
      p.x.resize(K);
      p.g.resize(static_cast<Eigen::Index>(K));
      p.w.resize(static_cast<Eigen::Index>(K));
      for (std::size_t k = 0; k < K; ++k) {
        const auto i = static_cast<Eigen::Index>(k);
        p.x[k] = Complex(0, 2 * std::numbers::pi * frf.frequency_hz[k] / omega0);
        p.g(i) = h[k];
        p.w(i) = 1 / std::max(std::abs(h[k]), 1e-6 * largest);  // relative error
      }
      problems.push_back(std::move(p));
    }
  }
  return problems;
}

Poles stacked_relocation_step(const Poles& poles, const std::vector<Problem>& channels) {
  const Eigen::Index N = detail::column_count(poles);
  const Eigen::Index K = static_cast<Eigen::Index>(channels.front().x.size());
  const Eigen::MatrixXcd phi = detail::basis(poles, channels.front().x);
  const auto C = static_cast<Eigen::Index>(channels.size());
  Eigen::MatrixXd reduced((N + 1) * C + 1, N + 1);
  double data_norm = 0;
  for (Eigen::Index c = 0; c < C; ++c) {
    const Problem& p = channels[static_cast<std::size_t>(c)];
    Eigen::MatrixXcd rows(K, 2 * N + 1);
    rows.leftCols(N) = p.w.asDiagonal() * phi;
    const Eigen::VectorXcd wg = p.w.cast<Complex>().cwiseProduct(p.g);
    rows.middleCols(N, N) = -(wg.asDiagonal() * phi);
    rows.col(2 * N) = -wg;
    data_norm += wg.squaredNorm();
    const Eigen::MatrixXd M = detail::stack(rows);
    const Eigen::MatrixXd R = M.householderQr().matrixQR().triangularView<Eigen::Upper>();
    reduced.middleRows(c * (N + 1), N + 1) = R.block(N, N, N + 1, N + 1);
  }
  // Relaxation: Re sum_k sigma(x_k) = K, scaled to the size of the data rows.
  const double scale = std::sqrt(data_norm) / static_cast<double>(K);
  const Eigen::Index last = reduced.rows() - 1;
  reduced.row(last).head(N) = scale * phi.colwise().sum().real();
  reduced(last, N) = scale * static_cast<double>(K);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(reduced.rows());
  rhs(last) = scale * static_cast<double>(K);
  Eigen::VectorXd x = detail::solve_scaled(reduced, rhs);
  double d_tilde = x(N);
  if (!(std::abs(d_tilde) > 1e-8)) {
    d_tilde = 1;  // degenerate relaxation: the classic normalisation d~ = 1
    x.head(N) =
        detail::solve_scaled(reduced.topRows(last).leftCols(N), -reduced.topRows(last).col(N));
  }
  return detail::zeros_of_sigma(poles, x.head(N), d_tilde, false);
}

double stacked_cost(const Poles& poles, const std::vector<Problem>& channels) {
  double cost = 0;
  for (const Problem& p : channels)
    cost += detail::weighted_cost(poles, detail::fit_residues(poles, p, false), p);
  return cost;
}

Poles relocate(const std::vector<Problem>& channels, const MimoFitOptions& options,
               MimoFitQuality& quality) {
  Poles poles = detail::starting_poles(channels.front(), options.modes);
  Poles best;
  double best_cost = std::numeric_limits<double>::infinity();
  constexpr double kSettling = 1e-3;  // as relocate_poles: keep the best of the late steps
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    Poles next = stacked_relocation_step(poles, channels);
    const double change = detail::pole_change(next, poles);
    poles = std::move(next);
    quality.iterations = iteration;
    quality.converged = change < options.tolerance;
    if (change < kSettling || quality.converged || iteration == options.max_iterations) {
      const double cost = stacked_cost(poles, channels);
      if (std::isfinite(cost) && cost <= best_cost) {
        best_cost = cost;
        best = poles;
      }
    }
    if (quality.converged) break;
  }
  return best.empty() ? poles : best;
}

// R = u v^T / (s - p) + conj, p = sigma + j wd, as the states [q, q'] of MimoMode: the real
// coordinates [Re z, Im z] of z' = p z + v^T u_in moved to q = Im z (after turning v's phase
// to make it as real as possible, so that input_velocity_shape = Im v is small or zero).
MimoMode mode_of_residue(Complex pole, Eigen::VectorXcd u, Eigen::VectorXcd v) {
  const double phase = 0.5 * std::arg(v.array().square().sum());
  v *= std::polar(1.0, -phase);
  u *= std::polar(1.0, phase);
  const double sigma = pole.real(), wd = pole.imag();
  MimoMode m;
  m.frequency_hz = std::abs(pole) / (2 * std::numbers::pi);
  m.damping_ratio = -sigma / std::abs(pole);
  m.input_shape = wd * v.real() + sigma * v.imag();
  m.output_shape = -2 * (sigma * u.real() + wd * u.imag()) / wd;
  m.output_velocity_shape = 2 * u.real() / wd;
  const Eigen::VectorXd iv = v.imag();
  // Left out when it is rounding only (its share of the numerator at the mode's frequency).
  if (iv.norm() * std::abs(pole) > 1e-13 * m.input_shape.norm()) m.input_velocity_shape = iv;
  return m;
}

}  // namespace

void validate(const FrfMatrixData& frf, const MimoFitOptions& options) {
  if (options.modes < 1 || options.modes > kMaxFitModes) {
    throw InvalidInput("modes", "must be in 1.." + std::to_string(kMaxFitModes) + ", got " +
                                    std::to_string(options.modes));
  }
  if (options.max_iterations < 1) throw InvalidInput("max_iterations", "must be >= 1");
  if (!(options.tolerance > 0) || !std::isfinite(options.tolerance))
    throw InvalidInput("tolerance", "must be a finite number > 0");
  const std::size_t n = frf.frequency_hz.size();
  if (n == 0) throw InvalidInput("frequency_hz", "must not be empty");
  for (std::size_t k = 0; k < n; ++k) {
    const double f = frf.frequency_hz[k];
    if (!std::isfinite(f) || f <= 0)
      throw InvalidInput(indexed("frequency_hz", k), "must be a finite frequency > 0 Hz");
    if (k > 0 && !(f > frf.frequency_hz[k - 1]))
      throw InvalidInput(indexed("frequency_hz", k), "must be greater than frequency_hz[" +
                                                         std::to_string(k - 1) +
                                                         "]: frequencies increase strictly");
  }
  const std::size_t outputs = frf.response.size();
  if (outputs == 0) throw InvalidInput("real", "must hold at least one output row");
  bool nonzero = false;
  for (std::size_t i = 0; i < outputs; ++i) {
    if (frf.response[i].size() != outputs)
      throw InvalidInput(indexed("real", i),
                         "has " + std::to_string(frf.response[i].size()) + " inputs, " +
                             std::to_string(outputs) +
                             " outputs: the matrix must be square (one input and one output per "
                             "axis of the group)");
    for (std::size_t j = 0; j < outputs; ++j) {
      const auto& h = frf.response[i][j];
      if (h.size() != n)
        throw InvalidInput(channel_name("real", i, j),
                           "has " + std::to_string(h.size()) + " values, frequency_hz has " +
                               std::to_string(n) + " (one frequency grid for every channel)");
      for (std::size_t k = 0; k < n; ++k) {
        if (!std::isfinite(h[k].real()))
          throw InvalidInput(indexed(channel_name("real", i, j), k), "must be a finite number");
        if (!std::isfinite(h[k].imag()))
          throw InvalidInput(indexed(channel_name("imag", i, j), k), "must be a finite number");
        nonzero = nonzero || h[k] != Complex(0, 0);
      }
    }
  }
  if (!nonzero) throw InvalidInput("real", "the measurement is zero everywhere");
  const std::size_t needed = 2 * static_cast<std::size_t>(options.modes) + 1;
  if (n < needed)
    throw InvalidInput("frequency_hz", "has " + std::to_string(n) + " points; fitting " +
                                           std::to_string(options.modes) +
                                           " modes needs at least " + std::to_string(needed));
}

MimoModalFit fit_mimo_modal_model(const FrfMatrixData& frf, const MimoFitOptions& options) {
  validate(frf, options);
  const std::vector<Problem> channels = channel_problems(frf);
  const auto axes = static_cast<Eigen::Index>(frf.response.size());
  MimoModalFit fit;
  const Poles poles = relocate(channels, options, fit.quality);
  for (const Complex& a : poles)
    if (!detail::is_pair(a))
      throw InvalidInput("modes", "the fit found a real pole (" +
                                      detail::format_number(a.real() * channels.front().omega0) +
                                      " rad/s): the measurement holds fewer than " +
                                      std::to_string(options.modes) +
                                      " resonances; fit fewer modes");
  // Residues of the shared poles per channel: r = (c_1 + j c_2) w0 in s (x = s / w0).
  std::vector<Eigen::MatrixXcd> residues(poles.size(), Eigen::MatrixXcd(axes, axes));
  for (Eigen::Index c = 0; c < axes * axes; ++c) {
    const Problem& p = channels[static_cast<std::size_t>(c)];
    const Eigen::VectorXd coefficients = detail::fit_residues(poles, p, false);
    for (std::size_t m = 0; m < poles.size(); ++m) {
      const auto col = static_cast<Eigen::Index>(2 * m);
      residues[m](c / axes, c % axes) =
          Complex(coefficients(col), coefficients(col + 1)) * p.omega0;
    }
  }
  std::vector<std::pair<MimoMode, double>> modes;
  for (std::size_t m = 0; m < poles.size(); ++m) {
    const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(residues[m],
                                                 Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::VectorXd s = svd.singularValues();
    const Eigen::VectorXcd u = svd.matrixU().col(0) * s(0);
    const Eigen::VectorXcd v = svd.matrixV().col(0).conjugate();
    modes.emplace_back(mode_of_residue(poles[m] * channels.front().omega0, u, v),
                       s.size() > 1 && s(0) > 0 ? s(1) / s(0) : 0.0);
  }
  std::sort(modes.begin(), modes.end(), [](const auto& a, const auto& b) {
    return a.first.frequency_hz < b.first.frequency_hz;
  });
  for (auto& [mode, residual] : modes) {
    fit.model.modes.push_back(std::move(mode));
    fit.quality.rank_one_residual.push_back(residual);
  }
  // Quality of the model as returned (rank-1 shapes), channel by channel.
  const std::size_t K = frf.frequency_hz.size();
  std::vector<Eigen::MatrixXcd> fitted(K);
  for (std::size_t k = 0; k < K; ++k)
    fitted[k] = mimo_modal_response(fit.model, frf.frequency_hz[k]);
  double error_total = 0, norm_total = 0;
  for (Eigen::Index i = 0; i < axes; ++i) {
    for (Eigen::Index j = 0; j < axes; ++j) {
      double error = 0, norm = 0;
      for (std::size_t k = 0; k < K; ++k) {
        const Complex measured =
            frf.response[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)][k];
        error += std::norm(fitted[k](i, j) - measured);
        norm += std::norm(measured);
      }
      error_total += error;
      norm_total += norm;
      fit.quality.per_channel.push_back({static_cast<int>(i), static_cast<int>(j),
                                         norm > 0 ? std::sqrt(error / norm) : std::sqrt(error)});
    }
  }
  fit.quality.relative_rms_error = std::sqrt(error_total / norm_total);
  fit.quality.points = static_cast<int>(K);
  return fit;
}

Eigen::MatrixXcd mimo_modal_response(const MimoModalModel& model, double frequency_hz) {
  const Complex s(0, 2 * std::numbers::pi * frequency_hz);
  const Eigen::Index axes = model.modes.empty() ? 0 : model.modes.front().input_shape.size();
  Eigen::MatrixXcd g = Eigen::MatrixXcd::Zero(axes, axes);
  for (const MimoMode& m : model.modes) {
    const double w = 2 * std::numbers::pi * m.frequency_hz;
    const Complex d = s * s + 2 * m.damping_ratio * w * s + w * w;
    // (sI - A)^-1 B of the states [q, q'] (mimo.hpp), then C.
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(axes);
    const Eigen::VectorXd& iv = m.input_velocity_shape.size() ? m.input_velocity_shape : zero;
    const Eigen::VectorXd& ov = m.output_velocity_shape.size() ? m.output_velocity_shape : zero;
    const Eigen::VectorXcd q =
        ((s + 2 * m.damping_ratio * w) * iv.cast<Complex>() + m.input_shape.cast<Complex>()) / d;
    const Eigen::VectorXcd qdot =
        (s * m.input_shape.cast<Complex>() - w * w * iv.cast<Complex>()) / d;
    g += m.output_shape.cast<Complex>() * q.transpose() + ov.cast<Complex>() * qdot.transpose();
  }
  return g;
}

}  // namespace quell
