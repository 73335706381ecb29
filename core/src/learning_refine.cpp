// Output-error refinement of a modal model from a measured run, by variable projection
// (Golub and Pereyra 1973): the output is linear in the residues (alpha_i, beta_i), so they are
// solved exactly for each trial of the nonlinear parameters (log w_i, log zeta_i), which
// Levenberg-Marquardt moves. Fitting in the time domain weighs the frequencies the trajectory
// really excites, which an H1 estimate from a 1 s motion cannot resolve.
#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include <unsupported/Eigen/MatrixFunctions>

#include "quell/error.hpp"
#include "quell/learning.hpp"

namespace quell {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

struct Record {
  Eigen::VectorXd v;  ///< command deviation u(k) - u(0), k = 0 .. L-1
  Eigen::VectorXd y;  ///< the fitted target: aligned measured deviation (or acceleration)
  double ts = 0;
  bool acceleration = false;
  bool free_response = false;
};

/// Rows the fit compares: all L samples for positions, 1 .. L-2 for accelerations.
Eigen::Index fitted_rows(const Record& r) {
  return r.acceleration ? r.v.size() - 2 : r.v.size();
}

/// Central second difference over rows 1 .. L-2 (the ends have no neighbour).
Eigen::VectorXd second_difference(const Eigen::VectorXd& x, double ts) {
  const Eigen::Index n = x.size() - 2;
  return (x.tail(n) - 2 * x.segment(1, n) + x.head(n)) / (ts * ts);
}

/// The columns of one mode: its forced responses [q, q'] to v of 1 / (s^2 + 2 zeta w s + w^2)
/// (ZOH-exact, from rest), and with free_response the first state's free motion from the unit
/// initial states e1, e2 (which span every output of the mode's unforced motion).
void mode_columns(const Record& r, double w, double zeta, Eigen::MatrixXd& raw,
                  Eigen::Ref<Eigen::MatrixXd> cols) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  M(0, 1) = 1;
  M(1, 0) = -w * w;
  M(1, 1) = -2 * zeta * w;
  M(1, 2) = 1;
  const Eigen::Matrix3d Phi = (M * r.ts).exp();
  const Eigen::Matrix2d A = Phi.topLeftCorner<2, 2>();
  const Eigen::Vector2d B = Phi.topRightCorner<2, 1>();
  const Eigen::Index L = r.v.size();
  raw.resize(L, r.free_response ? 4 : 2);
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (Eigen::Index k = 0; k < L; ++k) {
    raw(k, 0) = s(0);
    raw(k, 1) = s(1);
    s = A * s + B * r.v(k);
  }
  if (r.free_response) {
    Eigen::Matrix2d P = Eigen::Matrix2d::Identity();
    for (Eigen::Index k = 0; k < L; ++k) {
      raw(k, 2) = P(0, 0);
      raw(k, 3) = P(0, 1);
      P = A * P;
    }
  }
  for (Eigen::Index c = 0; c < raw.cols(); ++c)
    cols.col(c) = r.acceleration ? second_difference(raw.col(c), r.ts) : raw.col(c);
}

/// theta = (log w_1, log zeta_1, log w_2, ...).
struct Fit {
  Eigen::VectorXd residual;  ///< y - Phi x
  Eigen::VectorXd x;         ///< linear parameters, unscaled: alpha_1, beta_1, [free...], ...
  double cost = 0;           ///< ||residual||^2
};

class VariableProjection {
 public:
  VariableProjection(Record record, std::optional<double> dc_gain)
      : r_(std::move(record)), dc_gain_(dc_gain) {}

  int columns_per_mode() const { return r_.free_response ? 4 : 2; }

  /// Not thread-safe: the workspaces below are reused from call to call (each one is larger
  /// than malloc's mmap threshold, and fresh pages on every trial cost more than the fit).
  Fit solve(const Eigen::VectorXd& theta) const {
    const int modes = static_cast<int>(theta.size() / 2);
    const int per = columns_per_mode();
    const Eigen::Index K = modes * per;
    Eigen::MatrixXd& Phi = phi_;
    Phi.resize(fitted_rows(r_), K);
    for (int i = 0; i < modes; ++i)
      mode_columns(r_, std::exp(theta(2 * i)), std::exp(theta(2 * i + 1)), raw_,
                   Phi.middleCols(i * per, per));
    // Unit-norm columns: alpha and beta columns differ by about w, free ones by more.
    Eigen::VectorXd scale(K);
    for (Eigen::Index c = 0; c < K; ++c) {
      const double n = Phi.col(c).norm();
      scale(c) = n > 0 ? 1.0 / n : 1.0;
      Phi.col(c) *= scale(c);
    }
    Eigen::VectorXd xs(K);
    Fit f;
    if (!dc_gain_) {
      xs = lstsq(Phi, r_.y);
    } else {
      // Static gain sum alpha_i / w_i^2 = g, a linear equality c^T x = g: x = x_p + Z t with
      // Z an orthonormal basis of c's complement (null-space method).
      Eigen::VectorXd c = Eigen::VectorXd::Zero(K);
      for (int i = 0; i < modes; ++i) {
        const double w = std::exp(theta(2 * i));
        c(i * per) = scale(i * per) / (w * w);
      }
      const double cn = c.norm();
      const Eigen::VectorXd xp = c * (*dc_gain_ / (cn * cn));
      const Eigen::HouseholderQR<Eigen::MatrixXd> qr(c);
      const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(K, K);
      const Eigen::MatrixXd Z = Q.rightCols(K - 1);
      phiz_.noalias() = Phi * Z;
      f.residual.noalias() = r_.y - Phi * xp;
      xs = xp + Z * lstsq(phiz_, f.residual);
    }
    f.residual = r_.y;
    f.residual.noalias() -= Phi * xs;
    f.x = scale.cwiseProduct(xs);
    f.cost = f.residual.squaredNorm();
    return f;
  }

  const Record& record() const { return r_; }

 private:
  /// Minimum-norm least squares: closely spaced modes (42.53 and 42.60 Hz on the seed's X)
  /// make columns nearly parallel; their residues may then trade off, the fit may not.
  Eigen::VectorXd lstsq(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) const {
    cod_.setThreshold(1e-12);
    cod_.compute(A);
    return cod_.solve(b);
  }

  mutable Eigen::MatrixXd phi_, raw_, phiz_;
  mutable Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod_;
  Record r_;
  std::optional<double> dc_gain_;
};

struct LmResult {
  Eigen::VectorXd theta;
  Fit fit;
  int iterations = 0;
  bool converged = false;
};

/// Levenberg-Marquardt (Marquardt's diagonal scaling) with a forward-difference Jacobian;
/// the parameters stay within a factor 4 of the warm start (frequencies) and in
/// [1e-5, 10] (damping ratios).
LmResult levenberg_marquardt(const VariableProjection& vp, Eigen::VectorXd theta,
                             int max_iterations) {
  const Eigen::VectorXd lower = [&] {
    Eigen::VectorXd l(theta.size());
    for (Eigen::Index i = 0; i < theta.size(); i += 2)
      l(i) = theta(i) - std::log(4.0), l(i + 1) = std::log(1e-5);
    return l;
  }();
  const Eigen::VectorXd upper = [&] {
    Eigen::VectorXd u(theta.size());
    for (Eigen::Index i = 0; i < theta.size(); i += 2)
      u(i) = theta(i) + std::log(4.0), u(i + 1) = std::log(10.0);
    return u;
  }();
  LmResult out;
  out.theta = theta;
  out.fit = vp.solve(theta);
  const double y2 = vp.record().y.squaredNorm();
  double mu = 1e-3;
  const Eigen::Index P = theta.size();
  for (int it = 0; it < max_iterations; ++it) {
    out.iterations = it + 1;
    if (out.fit.cost <= 1e-28 * y2) {
      out.converged = true;
      break;
    }
    constexpr double h = 1e-6;  // relative step: theta are logarithms
    Eigen::MatrixXd J(out.fit.residual.size(), P);
    for (Eigen::Index p = 0; p < P; ++p) {
      Eigen::VectorXd t = out.theta;
      t(p) += h;
      J.col(p) = (vp.solve(t).residual - out.fit.residual) / h;
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd g = J.transpose() * out.fit.residual;
    bool accepted = false;
    for (int trial = 0; trial < 12 && !accepted; ++trial) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal() += mu * JtJ.diagonal().cwiseMax(1e-30);
      const Eigen::VectorXd step = -A.ldlt().solve(g);
      const Eigen::VectorXd t = (out.theta + step).cwiseMax(lower).cwiseMin(upper);
      const Fit f = vp.solve(t);
      if (std::isfinite(f.cost) && f.cost < out.fit.cost) {
        const double gain = (out.fit.cost - f.cost) / out.fit.cost;
        const double moved = (t - out.theta).lpNorm<Eigen::Infinity>();
        out.theta = t;
        out.fit = f;
        mu = std::max(mu / 3, 1e-12);
        accepted = true;
        if (gain < 1e-9 || moved < 1e-8) out.converged = true;
      } else {
        mu *= 4;
      }
    }
    if (!accepted || out.converged) {
      out.converged = true;  // no descent left at this precision: a (local) minimum
      break;
    }
  }
  return out;
}

Record make_record(const Eigen::VectorXd& command, const Eigen::VectorXd& measured, long delay,
                   double ts, const RefineOptions& o) {
  const Eigen::Index L = command.size() - delay;
  Record r;
  r.ts = ts;
  r.acceleration = o.quantity == MeasuredQuantity::kAcceleration;
  r.free_response = o.estimate_initial_state;
  const double u0 = command(0);
  r.v = command.head(L).array() - u0;
  const Eigen::VectorXd m = measured.segment(delay, L);
  r.y = r.acceleration ? Eigen::VectorXd(m.segment(1, L - 2)) : Eigen::VectorXd(m.array() - u0);
  return r;
}

/// Whether a fit with mean squared residual `fitted` explains the data better than one with
/// `other` beyond what fitting `parameters` numbers to noise does: the residual sum drops by
/// about parameters x sigma^2 (chi-square) when nothing but noise is fitted; three times that.
bool significantly_better(double fitted, double other, double samples, Eigen::Index parameters) {
  const double drop = (other - fitted) * samples;
  return drop > 3.0 * static_cast<double>(parameters) * fitted + 1e-300;
}

PredictionError prediction_error(const Eigen::VectorXd& residual, const Eigen::VectorXd& y) {
  PredictionError e;
  const double n = static_cast<double>(residual.size());
  e.rms = std::sqrt(residual.squaredNorm() / n);
  e.max = residual.cwiseAbs().maxCoeff();
  const double scale = std::sqrt(y.squaredNorm() / n);
  e.relative = scale > 0 ? e.rms / scale : 0.0;
  return e;
}

/// `residual` less its least-squares fit by the free motions of `model`'s modes (their
/// unforced response from the record's unknown first state, two columns per mode).
Eigen::VectorXd free_response_residual(const Record& r, const ModalModel& model,
                                       const Eigen::VectorXd& residual) {
  const Eigen::Index modes = static_cast<Eigen::Index>(model.modes.size());
  Eigen::MatrixXd free(fitted_rows(r), 2 * modes), cols(fitted_rows(r), 4), raw;
  for (Eigen::Index i = 0; i < modes; ++i) {
    const Mode& m = model.modes[static_cast<std::size_t>(i)];
    mode_columns(r, kTwoPi * m.frequency_hz, std::max(m.damping_ratio, 1e-5), raw, cols);
    free.middleCols(2 * i, 2) = cols.rightCols(2);
  }
  for (Eigen::Index c = 0; c < free.cols(); ++c)  // unit columns, as in the fit's solve
    if (const double n = free.col(c).norm(); n > 0) free.col(c) /= n;
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod;
  cod.setThreshold(1e-12);
  cod.compute(free);
  return residual - free * cod.solve(residual);
}

void validate_run(const ModalModel& start, const Eigen::VectorXd& command,
                  const Eigen::VectorXd& measured, double ts) {
  if (start.modes.empty()) throw InvalidInput("model.modes", "must list at least one mode");
  try {
    validate(PlantModel{start});
  } catch (const InvalidInput& e) {
    throw e.at("model");
  }
  if (!std::isfinite(ts) || ts <= 0)
    throw InvalidInput("sample_time_s", "must be a finite number > 0 s");
  if (command.size() < 16) throw InvalidInput("command", "needs at least 16 samples");
  if (measured.size() != command.size())
    throw InvalidInput("measured", "has " + std::to_string(measured.size()) +
                                       " samples but the command has " +
                                       std::to_string(command.size()));
  for (Eigen::Index k = 0; k < command.size(); ++k) {
    if (!std::isfinite(command(k)))
      throw InvalidInput(indexed("command", k), "must be a finite number");
    if (!std::isfinite(measured(k)))
      throw InvalidInput(indexed("measured", k), "must be a finite number");
  }
}

}  // namespace

// White noise of RMS sigma has second differences of RMS sqrt(6) sigma; a model's miss on a
// sampled motion has almost none (a 0.2 % gain error of the seed's 1 s motion: 1e-8 of it).
double measurement_noise_rms(const Eigen::VectorXd& residual) {
  const Eigen::Index n = residual.size() - 2;
  if (n < 1) return 0;
  const Eigen::VectorXd d2 = residual.tail(n) - 2 * residual.segment(1, n) + residual.head(n);
  return std::sqrt(d2.squaredNorm() / (6.0 * static_cast<double>(n)));
}

ModelRefinement refine_modal_model(const ModalModel& start, const Eigen::VectorXd& command,
                                   const Eigen::VectorXd& measured, double ts,
                                   const RefineOptions& o) {
  validate_run(start, command, measured, ts);
  const long n = static_cast<long>(command.size());
  const long most = n / 2;  // a delay must leave at least half the record to fit
  if (o.delay_samples && (*o.delay_samples < 0 || *o.delay_samples > most))
    throw InvalidInput("delay_samples", "must be from 0 to " + std::to_string(most) +
                                            " (half the record), got " +
                                            std::to_string(*o.delay_samples));
  if (o.max_iterations < 1) throw InvalidInput("max_iterations", "must be >= 1");

  ModelRefinement out;
  out.model = start;
  const Eigen::VectorXd predicted = predict_measurement(PlantModel{start}, command, ts, o.quantity);
  if (o.delay_samples) {
    out.delay = {*o.delay_samples, 0.0};
  } else {
    out.delay = estimate_delay(predicted, measured,
                               std::clamp(o.max_delay_samples, 0L, std::max(0L, n / 4)));
    out.delay_estimated = true;
  }
  std::optional<double> dc_gain;
  if (o.keep_dc_gain) {
    double g = 0;
    for (const Mode& m : start.modes) g += m.alpha / std::pow(kTwoPi * m.frequency_hz, 2);
    dc_gain = g;
  }
  Eigen::VectorXd theta0(2 * start.modes.size());
  for (std::size_t i = 0; i < start.modes.size(); ++i) {
    theta0(2 * i) = std::log(kTwoPi * start.modes[i].frequency_hz);
    theta0(2 * i + 1) = std::log(std::max(start.modes[i].damping_ratio, 1e-5));
  }

  const auto before_at = [&](long d) {
    const Record r = make_record(command, measured, d, ts, o);
    const Eigen::Index L = command.size() - d;
    Eigen::VectorXd p = predicted.head(L);
    if (o.quantity == MeasuredQuantity::kPosition) p.array() -= command(0);
    const Eigen::VectorXd model =
        o.quantity == MeasuredQuantity::kAcceleration ? Eigen::VectorXd(p.segment(1, L - 2)) : p;
    Eigen::VectorXd residual = r.y - model;
    // A record that starts mid-motion: the start model gets the free response from its best
    // initial state too, as the fit does, so that the two are compared like with like (from
    // rest it would miss that motion, and any refit of such a window would look better).
    if (r.free_response) residual = free_response_residual(r, start, residual);
    return prediction_error(residual, r.y);
  };

  // The fit at one delay; the mean squared residual compares delays (their overlaps differ).
  struct DelayFit {
    LmResult lm;
    Record record;
    double mse = 0;
  };
  std::map<long, DelayFit> fits;
  int iterations = 0;
  const auto fit_at = [&](long d, const Eigen::VectorXd& theta) -> const DelayFit& {
    if (auto it = fits.find(d); it != fits.end()) return it->second;
    Record record = make_record(command, measured, d, ts, o);
    const VariableProjection vp(record, dc_gain);
    LmResult lm = levenberg_marquardt(vp, theta, o.max_iterations);
    iterations += lm.iterations;
    const double mse = lm.fit.cost / double(lm.fit.residual.size());
    return fits.emplace(d, DelayFit{std::move(lm), std::move(record), mse}).first->second;
  };
  long delay = out.delay.samples;
  fit_at(delay, theta0);
  // A model error looks like a delay to the correlation (2-3 ms on the seed axes with 5 % /
  // 30 % errors), and a modal model absorbs a delay of a few ms with a residual of 0.01 um on a
  // 1 s motion: from one run the two cannot be told apart. So an estimated delay is used only
  // when the data demand it: when the fit without delay is clearly worse.
  out.correlated_delay_samples = delay;
  if (out.delay_estimated && delay != 0) {
    // The fits at the correlation's delay and at none decide: the delay is kept only when its
    // fit is better beyond fitting noise; where the two are that close the message says so.
    const DelayFit& with_delay = fits.at(delay);
    const DelayFit& without = fit_at(0, theta0);
    const double samples = static_cast<double>(with_delay.lm.fit.residual.size());
    const Eigen::Index parameters = with_delay.lm.fit.x.size() + with_delay.lm.theta.size();
    const bool clear = significantly_better(with_delay.mse, without.mse, samples, parameters) ||
                       significantly_better(without.mse, with_delay.mse, samples, parameters);
    const long suggested = delay;
    // Conservative: a wrong delay, once kept (a stream keeps its first), spoils every later
    // fit, while a latency that is known can be given.
    if (!significantly_better(with_delay.mse, without.mse, samples, parameters)) delay = 0;
    if (!clear)
      out.message = "the correlation suggested a delay of " + std::to_string(suggested) +
                    " samples; the model fits the run about as well with " +
                    std::to_string(suggested) +
                    " as with 0 (a model error can look like a "
                    "delay, and a model can absorb one), used " +
                    std::to_string(delay) + " - give delay_samples if the latency is known";
  }
  const DelayFit& chosen = fits.at(delay);
  const LmResult& lm = chosen.lm;
  const VariableProjection vp(chosen.record, dc_gain);
  out.delay.samples = delay;
  out.iterations = iterations;
  out.converged = lm.converged;
  out.samples_used = static_cast<long>(lm.fit.residual.size());
  out.before = before_at(delay);
  out.after = prediction_error(lm.fit.residual, vp.record().y);
  out.noise_rms = measurement_noise_rms(lm.fit.residual);
  // Noise alone lowers a fit's residual by about (parameters x sigma^2): a smaller gain is no
  // evidence, and taking it would move the model with every run's noise.
  if (!significantly_better(out.after.rms * out.after.rms, out.before.rms * out.before.rms,
                            static_cast<double>(out.samples_used),
                            lm.fit.x.size() + lm.theta.size())) {
    out.after = out.before;
    out.message += std::string(out.message.empty() ? "" : "; ") +
                   "the refined model predicts the run no better than the current one, beyond "
                   "what the noise explains; kept the current model";
    return out;
  }
  const int per = vp.columns_per_mode();
  for (std::size_t i = 0; i < start.modes.size(); ++i) {
    Mode& m = out.model.modes[i];
    m.frequency_hz = std::exp(lm.theta(2 * i)) / kTwoPi;
    m.damping_ratio = std::exp(lm.theta(2 * i + 1));
    m.alpha = lm.fit.x(i * per);
    m.beta = lm.fit.x(i * per + 1);
  }
  if (!lm.converged)
    out.message += std::string(out.message.empty() ? "" : "; ") + "stopped after " +
                   std::to_string(lm.iterations) +
                   " iterations before the fit settled (max_iterations)";
  return out;
}

}  // namespace quell
