// Internals shared by the identification sources (not installed).
#pragma once

#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "quell/identify.hpp"

namespace quell::detail {

using Complex = std::complex<double>;

/// "12.5" for error messages.
std::string format_number(double value);

/// The measurement restricted to the band, with the weights the fit uses.
struct BandData {
  std::vector<double> frequency_hz;
  std::vector<Complex> value;  // G_k
  std::vector<double> weight;  // w_k > 0 (points of weight 0 are dropped)
};

/// Validated measurement -> band data.
BandData select_band(const FrfData& frf);

/// The fitting problem in its working variable x: s / w0 (continuous, scaled by the band's
/// geometric mean w0) or z = exp(j w Ts) (sampled data).
struct Problem {
  std::vector<Complex> x;  // x_k at the measured points
  Eigen::VectorXcd g;      // G_k
  Eigen::VectorXd w;       // w_k
  bool discrete = false;
  double omega0 = 1;         // rad/s (continuous)
  double sample_time_s = 0;  // Ts (discrete)
  Complex dc_point() const { return discrete ? Complex(1, 0) : Complex(0, 0); }
};

/// Poles in the working variable; a complex pair is stored once, with imag > 0.
using Poles = std::vector<Complex>;

/// 1 / z without the NaN/Inf recovery of the library's complex division (z is never 0 here).
inline Complex reciprocal(const Complex& z) {
  const double n = z.real() * z.real() + z.imag() * z.imag();
  return {z.real() / n, -z.imag() / n};
}

inline bool is_pair(const Complex& a) {
  return a.imag() != 0;
}

/// Rows [Re; Im] of a complex matrix / vector (real least squares from complex equations).
inline Eigen::MatrixXd stack(const Eigen::MatrixXcd& m) {
  Eigen::MatrixXd out(2 * m.rows(), m.cols());
  out.topRows(m.rows()) = m.real();
  out.bottomRows(m.rows()) = m.imag();
  return out;
}

inline Eigen::VectorXd stack(const Eigen::VectorXcd& v) {
  Eigen::VectorXd out(2 * v.size());
  out.head(v.size()) = v.real();
  out.tail(v.size()) = v.imag();
  return out;
}

/// Columns of the real partial-fraction basis: 2 per pair, 1 per real pole.
Eigen::Index column_count(const Poles& poles);

/// Phi (K x N): for a pair a, phi_1 = 1/(x - a) + 1/(x - a*), phi_2 = j/(x - a) - j/(x - a*)
/// (residue r = c_1 + j c_2); for a real pole phi = 1/(x - a).
Eigen::MatrixXcd basis(const Poles& poles, const std::vector<Complex>& x);

/// A pole moved to the stable region (left half plane / inside the unit circle) with a margin.
Complex stabilized(Complex pole, bool discrete);

/// Least squares min ||M x - rhs|| with every column of M normalised first (conditioning).
Eigen::VectorXd solve_scaled(Eigen::MatrixXd M, const Eigen::VectorXd& rhs);

/// The zeros of the relocation's sigma(x) = c~^T (xI - A)^-1 b + d~, stabilized: the new poles.
Poles zeros_of_sigma(const Poles& poles, const Eigen::VectorXd& c_tilde, double d_tilde,
                     bool discrete);

/// Largest pole displacement relative to the pole's size; infinity if the structure changed.
double pole_change(Poles a, Poles b);

/// M lightly damped starting pairs spread linearly over the band of `p`.
Poles starting_poles(const Problem& p, int modes);

/// Vector fitting: starting poles relocated until they settle (or max_iterations); returns the
/// poles with the best residue fit. `iterations` and `converged` are set.
Poles relocate_poles(const Problem& p, const FitOptions& options, int& iterations, bool& converged);

/// Residues of fixed poles by weighted linear least squares, optionally with G(dc) = 1.
Eigen::VectorXd fit_residues(const Poles& poles, const Problem& p, bool unity_dc_gain);

/// Maximum-likelihood refinement (weighted nonlinear least squares over poles and residues,
/// Levenberg-Marquardt) from the vector-fitting result; poles stay stable. Returns the number
/// of accepted steps.
int refine(Poles& poles, Eigen::VectorXd& c, const Problem& p, bool unity_dc_gain,
           const std::function<void(double)>& progress);

/// sum_k w_k^2 |G(x_k) - G_k|^2.
double weighted_cost(const Poles& poles, const Eigen::VectorXd& c, const Problem& p);

/// Poles and residues -> modes of Eq. 1 (continuous, SI units), sorted by frequency. Sampled
/// data are mapped back exactly (inverse of the zero-order-hold discretization).
ModalModel to_modal(const Poles& poles, const Eigen::VectorXd& c, const Problem& p);

/// Quality of `model` against the band data; `fitted` holds the model's response at the band's
/// points (continuous, or of its ZOH discretization for sampled data).
FitQuality assess_fit(const ModalModel& model, const BandData& band,
                      const std::vector<Complex>& fitted);

}  // namespace quell::detail
