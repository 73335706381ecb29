// The seed butterfly of tests/data/make_seed_job.py, generated in C++ from the same formula so
// that the scaling runs can use any length (the bundled JSON jobs are 10^4 samples):
//   r(th) = exp(sin th) - 2 cos(4 th) + sin^5((2 th - pi) / 24),  X = r sin th,  Y = r cos th,
//   th(t) = 2 pi turns s(t / T),  s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,
//   x_d = S (X(th) - X(0)),  y_d = S (Y(th) - Y(0)).
// S is the script's: the one-turn, 1 s path on the 10 kHz grid peaks at exactly 100 mm/s.
#pragma once

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Dense>

namespace quell::bench {

struct PlanarPath {
  Eigen::VectorXd x, y;  ///< mm
};

namespace detail {

/// X, Y and dX/dth, dY/dth of the butterfly.
inline void butterfly_point(double th, double& X, double& Y, double& X1, double& Y1) {
  const double a = (2 * th - std::numbers::pi) / 24, sa = std::sin(a), ca = std::cos(a);
  const double r = std::exp(std::sin(th)) - 2 * std::cos(4 * th) + std::pow(sa, 5);
  const double r1 =
      std::cos(th) * std::exp(std::sin(th)) + 8 * std::sin(4 * th) + 5 * std::pow(sa, 4) * ca / 12;
  const double st = std::sin(th), ct = std::cos(th);
  X = r * st, Y = r * ct;
  X1 = r1 * st + r * ct, Y1 = r1 * ct - r * st;
}

}  // namespace detail

/// The script's uniform scale S, mm: 100 mm/s over both axes of the one-turn 1 s path sampled
/// at 10 kHz (velocity by the chain rule, as the script).
inline double seed_scale() {
  double vmax = 0, X, Y, X1, Y1;
  for (int k = 0; k <= 10000; ++k) {
    const double tau = k / 10000.0;
    const double w =
        2 * std::numbers::pi * (30 * tau * tau - 60 * std::pow(tau, 3) + 30 * std::pow(tau, 4));
    detail::butterfly_point(
        2 * std::numbers::pi *
            (10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5)),
        X, Y, X1, Y1);
    vmax = std::max({vmax, std::abs(X1 * w), std::abs(Y1 * w)});
  }
  return 100.0 / vmax;
}

/// `samples` samples (E = samples - 1) of `turns` turns of the butterfly under the quintic time
/// law, at scale `scale` mm. With turns = E Ts / 1 s the angular speed profile is the seed's.
inline PlanarPath butterfly(long samples, double turns, double scale) {
  PlanarPath p{Eigen::VectorXd(samples), Eigen::VectorXd(samples)};
  double X0, Y0, X, Y, X1, Y1;
  detail::butterfly_point(0, X0, Y0, X1, Y1);
  const double E = static_cast<double>(samples - 1);
  for (long k = 0; k < samples; ++k) {
    const double tau = static_cast<double>(k) / E;
    const double s = 10 * std::pow(tau, 3) - 15 * std::pow(tau, 4) + 6 * std::pow(tau, 5);
    detail::butterfly_point(2 * std::numbers::pi * turns * s, X, Y, X1, Y1);
    p.x(k) = scale * (X - X0);
    p.y(k) = scale * (Y - Y0);
  }
  p.x(0) = p.y(0) = 0;
  return p;
}

}  // namespace quell::bench
