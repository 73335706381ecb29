// Identification of a coupled axis group (claim 11) from a measured FRF matrix H_ij(j w):
// common poles for every channel by vector fitting on the stacked channels (the relaxed
// relocation of identify.hpp, one sigma for all channels), then per mode the complex residue
// matrix by linear least squares, factored rank-1 (SVD) into an output shape and an input
// shape: a C1 "mimo_modal" plant. Pure numerics, no I/O.
#pragma once

#include <complex>
#include <vector>

#include <Eigen/Dense>

#include "quell/identify.hpp"
#include "quell/mimo.hpp"

namespace quell {

/// A measured FRF matrix at strictly increasing frequencies shared by every channel.
struct FrfMatrixData {
  std::vector<double> frequency_hz;  ///< f_k, Hz, > 0, strictly increasing
  /// response[i][j][k] = H_ij(j 2 pi f_k), input j to output i (output units per input unit).
  /// Square (one input and one output per axis of the group).
  std::vector<std::vector<std::vector<std::complex<double>>>> response;
};

/// Settings of fit_mimo_modal_model.
struct MimoFitOptions {
  int modes = 0;             ///< M, shared modes (complex pole pairs), 1..kMaxFitModes
  int max_iterations = 30;   ///< pole relocations, >= 1
  double tolerance = 1e-10;  ///< stop when no pole moves more than this, relative to |pole|
};

/// How well the fitted model matches one channel of the measurement.
struct ChannelFitQuality {
  int output = 0;
  int input = 0;
  double relative_rms_error = 0;  ///< ||H_fit - H_meas|| / ||H_meas|| over the points
};

struct MimoFitQuality {
  double relative_rms_error = 0;               ///< over all channels stacked
  int points = 0;                              ///< frequencies
  int iterations = 0;                          ///< pole relocations done
  bool converged = false;                      ///< poles settled within tolerance
  std::vector<ChannelFitQuality> per_channel;  ///< row-major: output, then input
  /// Per mode (the model's order): second / first singular value of its residue matrix, the
  /// part the rank-1 shapes leave out (0 for an exact modal plant).
  std::vector<double> rank_one_residual;
};

struct MimoModalFit {
  MimoModalModel model;  ///< modes sorted by frequency, stable
  MimoFitQuality quality;
};

/// Throws InvalidInput naming the C1 field ("frequency_hz[3]", "real[1][0]", "imag[0][1][7]",
/// "modes") for: an empty or non-square matrix, channels whose length differs from
/// frequency_hz (one grid for all channels), non-finite values, frequencies <= 0 or not
/// strictly increasing, fewer than 2 M + 1 points, M outside 1..kMaxFitModes, bad iteration
/// settings, a measurement that is zero everywhere.
void validate(const FrfMatrixData& frf, const MimoFitOptions& options);

/// Fits options.modes shared modes to the FRF matrix (validated first). Deterministic.
/// Weights are relative (1 / |H_ij,k|, floored at 1e-6 of the largest value). A fit whose
/// poles come out real is refused (InvalidInput "modes": fewer modes).
MimoModalFit fit_mimo_modal_model(const FrfMatrixData& frf, const MimoFitOptions& options);

/// G(j 2 pi f) (outputs x inputs) of a MIMO modal model, evaluated directly.
Eigen::MatrixXcd mimo_modal_response(const MimoModalModel& model, double frequency_hz);

}  // namespace quell
