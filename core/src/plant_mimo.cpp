// MIMO plants of coupled axis groups: validation, realization, ZOH, channels, simulation.
#include <cmath>
#include <cstdio>
#include <numbers>

#include <unsupported/Eigen/MatrixFunctions>

#include "quell/error.hpp"
#include "quell/mimo.hpp"

namespace quell {
namespace {

std::string size_of(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

void require_finite(const Eigen::MatrixXd& m, const std::string& field) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      if (!std::isfinite(m(r, c)))
        throw InvalidInput(field + "[" + std::to_string(r) + "][" + std::to_string(c) + "]",
                           "must be a finite number");
}

void require_finite(const Eigen::VectorXd& v, const std::string& field) {
  for (Eigen::Index k = 0; k < v.size(); ++k)
    if (!std::isfinite(v(k))) throw InvalidInput(indexed(field, k), "must be a finite number");
}

void validate_form(const MimoStateSpaceModel& ss, int axes) {
  const auto n = ss.a.rows();
  const std::string ax = std::to_string(axes);
  if (n == 0 || ss.a.cols() != n)
    throw InvalidInput("a", "must be a non-empty square matrix, got " + size_of(ss.a));
  if (ss.b.rows() != n || ss.b.cols() != axes)
    throw InvalidInput("b", "must be " + std::to_string(n) + "x" + ax +
                                " (one input per axis of the group), got " + size_of(ss.b));
  if (ss.c.rows() != axes || ss.c.cols() != n)
    throw InvalidInput("c", "must be " + ax + "x" + std::to_string(n) +
                                " (one output per axis of the group), got " + size_of(ss.c));
  if (ss.d.size() != 0 && (ss.d.rows() != axes || ss.d.cols() != axes))
    throw InvalidInput("d", "must be " + ax + "x" + ax + " or absent, got " + size_of(ss.d));
  require_finite(ss.a, "a");
  require_finite(ss.b, "b");
  require_finite(ss.c, "c");
  require_finite(ss.d, "d");
  if (ss.sample_time_s && !(std::isfinite(*ss.sample_time_s) && *ss.sample_time_s > 0))
    throw InvalidInput("sample_time_s", "must be a finite number > 0 s or absent (continuous)");
}

void validate_form(const MimoModalModel& modal, int axes) {
  if (modal.modes.empty()) throw InvalidInput("modes", "must list at least one mode");
  for (std::size_t i = 0; i < modal.modes.size(); ++i) {
    const MimoMode& m = modal.modes[i];
    const std::string at = indexed("modes", i);
    if (!(std::isfinite(m.frequency_hz) && m.frequency_hz > 0))
      throw InvalidInput(at + ".frequency_hz", "must be a finite number > 0 Hz");
    if (!(std::isfinite(m.damping_ratio) && m.damping_ratio > 0))
      throw InvalidInput(at + ".damping_ratio",
                         "must be a finite number > 0 (an undamped mode never settles)");
    const std::pair<const Eigen::VectorXd*, const char*> shapes[] = {
        {&m.input_shape, "input_shape"},
        {&m.output_shape, "output_shape"},
        {&m.output_velocity_shape, "output_velocity_shape"},
        {&m.input_velocity_shape, "input_velocity_shape"}};
    for (const auto& [v, name] : shapes) {
      const bool optional = v == &m.output_velocity_shape || v == &m.input_velocity_shape;
      if (v->size() != axes && !(optional && v->size() == 0))
        throw InvalidInput(at + "." + name, "must have one value per axis of the group (" +
                                                std::to_string(axes) + "), got " +
                                                std::to_string(v->size()));
      require_finite(*v, at + "." + name);
    }
  }
}

MimoSystem realize(const MimoStateSpaceModel& ss) {
  MimoSystem s{ss.a, ss.b, ss.c, ss.d, ss.sample_time_s};
  if (s.D.size() == 0) s.D = Eigen::MatrixXd::Zero(ss.c.rows(), ss.b.cols());
  return s;
}

/// States [q, q'] per mode (fbs_reference.py's modal convention, one shared q per mode).
MimoSystem realize(const MimoModalModel& modal) {
  const auto nm = static_cast<Eigen::Index>(modal.modes.size());
  const Eigen::Index axes = modal.modes.front().input_shape.size();
  MimoSystem s;
  s.A = Eigen::MatrixXd::Zero(2 * nm, 2 * nm);
  s.B = Eigen::MatrixXd::Zero(2 * nm, axes);
  s.C = Eigen::MatrixXd::Zero(axes, 2 * nm);
  s.D = Eigen::MatrixXd::Zero(axes, axes);
  for (Eigen::Index k = 0; k < nm; ++k) {
    const MimoMode& m = modal.modes[k];
    const double w = 2 * std::numbers::pi * m.frequency_hz;
    s.A.block(2 * k, 2 * k, 2, 2) << 0, 1, -w * w, -2 * m.damping_ratio * w;
    s.B.row(2 * k + 1) = m.input_shape.transpose();
    if (m.input_velocity_shape.size() > 0) s.B.row(2 * k) = m.input_velocity_shape.transpose();
    s.C.col(2 * k) = m.output_shape;
    if (m.output_velocity_shape.size() > 0) s.C.col(2 * k + 1) = m.output_velocity_shape;
  }
  return s;
}

}  // namespace

void validate(const MimoPlantModel& model, int axes) {
  std::visit([&](const auto& form) { validate_form(form, axes); }, model);
  const MimoSystem s = to_state_space(model);
  const Eigen::VectorXcd poles = Eigen::EigenSolver<Eigen::MatrixXd>(s.A, false).eigenvalues();
  for (Eigen::Index i = 0; i < poles.size(); ++i) {
    const std::complex<double> p = poles(i);
    const bool stable = s.sample_time_s ? std::abs(p) < 1.0 : p.real() < 0.0;
    if (stable) continue;
    char buf[96];
    std::snprintf(buf, sizeof buf, "%.6g%+.6gi", p.real(), p.imag());
    throw InvalidInput("", std::string("plant is unstable: pole ") + buf +
                               (s.sample_time_s ? " is not inside the unit circle"
                                                : " is not in the open left half plane") +
                               "; Quell needs a stable closed-loop model of the axis group");
  }
}

MimoSystem to_state_space(const MimoPlantModel& model) {
  return std::visit([](const auto& form) { return realize(form); }, model);
}

MimoSystem discretize_zoh(const MimoSystem& sys, double sample_time_s) {
  if (!std::isfinite(sample_time_s) || sample_time_s <= 0)
    throw InvalidInput("sample_time_s", "must be a finite number > 0 s");
  if (sys.sample_time_s) {
    if (std::abs(*sys.sample_time_s - sample_time_s) > 1e-9 * sample_time_s)
      throw InvalidInput("sample_time_s",
                         "discrete plant was identified at " + std::to_string(*sys.sample_time_s) +
                             " s but the job samples at " + std::to_string(sample_time_s) + " s");
    return sys;
  }
  const int n = sys.order(), m = sys.inputs();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = sys.A * sample_time_s;
  M.topRightCorner(n, m) = sys.B * sample_time_s;
  const Eigen::MatrixXd Phi = M.exp();
  return {Phi.topLeftCorner(n, n), Phi.topRightCorner(n, m), sys.C, sys.D, sample_time_s};
}

LinearSystem channel(const MimoSystem& sys, int output, int input) {
  LinearSystem s;
  s.A = sys.A;
  s.B = sys.B.col(input);
  s.C = sys.C.row(output);
  s.D = sys.D(output, input);
  s.sample_time_s = sys.sample_time_s;
  return s;
}

Eigen::MatrixXd simulate(const MimoSystem& sys, const Eigen::MatrixXd& U) {
  Eigen::MatrixXd Y(U.rows(), sys.outputs());
  Eigen::VectorXd s = Eigen::VectorXd::Zero(sys.order()), next(sys.order());
  for (Eigen::Index k = 0; k < U.rows(); ++k) {
    const auto u = U.row(k).transpose();
    Y.row(k) = (sys.C * s + sys.D * u).transpose();
    next.noalias() = sys.A * s + sys.B * u;
    s.swap(next);
  }
  return Y;
}

}  // namespace quell
