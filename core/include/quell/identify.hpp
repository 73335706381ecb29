// Plant identification: measured frequency responses (FRF) and excitation records (input and
// output of a test) to the modal model of Eq. 1. Pure numerics, no I/O.
//
// The patent identified its Table 1 models from measured FRFs with the rational fraction
// polynomial method. Quell fits the same modal form by vector fitting (Gustavsen and Semlyen
// 1999, with the relaxed pole identification of Gustavsen 2006): complex-conjugate starting
// poles are relocated by linear least squares until they settle, unstable poles are reflected
// into the left half plane after every step (stable by construction), and the residues of the
// final poles give each mode's (frequency_hz, damping_ratio, alpha, beta).
#pragma once

#include <functional>
#include <optional>
#include <utility>
#include <vector>

#include "quell/plant.hpp"

namespace quell {

/// A measured frequency response G(j 2 pi f) at strictly increasing frequencies.
struct FrfData {
  std::vector<double> frequency_hz;  ///< f_k, Hz, > 0, strictly increasing
  std::vector<double> real;          ///< Re G(j 2 pi f_k), output units per input unit
  std::vector<double> imag;          ///< Im G(j 2 pi f_k)
  /// Per-point weights w_k >= 0 of the fit (it minimizes sum_k w_k^2 |G_fit - G_k|^2). Empty:
  /// w_k = 1 / |G_k| (relative error, right for noise proportional to the response).
  std::vector<double> weights;
  /// Only points with band_hz->first <= f_k <= band_hz->second are fitted and judged, Hz.
  std::optional<std::pair<double, double>> band_hz;
  /// Set when the FRF is of a sampled system behind a zero-order hold, G(exp(j 2 pi f Ts))
  /// (what estimate_frf_h1 returns): the fit is then done in z and mapped back to the
  /// continuous Eq. 1 exactly (inverse ZOH), so no frequency needs to be far below Nyquist.
  std::optional<double> sample_time_s;
  /// Magnitude-squared coherence per point (0..1) when the FRF was estimated from records;
  /// empty for a measured FRF. Informative only: the fit reads `weights`.
  std::vector<double> coherence;
};

/// Settings of fit_modal_model.
struct FitOptions {
  int modes = 0;               ///< M, number of modes of Eq. 1 (complex pole pairs), >= 1
  bool unity_dc_gain = false;  ///< constrain sum alpha_i / w_i^2 = 1 (linear equality on the
                               ///< residues of the final poles, not a rescale)
  int max_iterations = 30;     ///< pole relocations, >= 1
  double tolerance = 1e-10;    ///< stop when no pole moves more than this, relative to |pole|
  bool refine = true;          ///< then minimize the weighted error over poles and residues
                               ///< (maximum likelihood for the weights' noise model)
  /// Called on the fitting thread with the fraction done (0..1, ends with 1): relocation
  /// iterations up to 0.5, refinement steps up to 0.95 (each stage may end early).
  std::function<void(double fraction_done)> progress;
};

/// Largest M that fit_modal_model accepts.
inline constexpr int kMaxFitModes = 50;

/// How well one fitted mode matches the measurement near its resonance.
struct ModeFitQuality {
  std::pair<double, double> band_hz{0, 0};  ///< half-power band f (1 -+ zeta), widened to hold
                                            ///< at least 3 measured points, clipped to the band
  int points = 0;                           ///< measured points in band_hz
  double relative_rms_error = 0;            ///< ||G_fit - G_meas|| / ||G_meas|| over those points
  double dc_gain = 0;                       ///< the mode's share of the static gain, alpha / w^2
};

/// How well the fitted model matches the measurement (not the unknown true plant).
struct FitQuality {
  double relative_rms_error = 0;  ///< ||G_fit - G_meas||_2 / ||G_meas||_2 over the band
  double weighted_rms_error = 0;  ///< sqrt(sum w^2 |e|^2 / sum w^2 |G_meas|^2) with the fit's
                                  ///< weights: the RMS relative error per point by default
  std::pair<double, double> band_hz{0, 0};  ///< first and last fitted frequency, Hz
  int points = 0;                           ///< fitted points
  int iterations = 0;                       ///< pole relocations done
  bool converged = false;                   ///< poles settled within tolerance
  int refinement_steps = 0;                 ///< accepted Levenberg-Marquardt steps
  double dc_gain = 0;                       ///< sum alpha_i / w_i^2 of the fitted model
  std::vector<ModeFitQuality> per_mode;     ///< in the order of ModalFit::model.modes
};

struct ModalFit {
  ModalModel model;    ///< modes sorted by frequency; stable (damping_ratio > 0)
  FitQuality quality;  ///< of `model` against the measurement
};

/// Throws InvalidInput naming the field (relative to the FRF object: "frequency_hz[5]",
/// "real", "weights[2]", "band_hz", "modes") for: empty or mismatched arrays, non-finite
/// values, frequencies <= 0 or not strictly increasing, negative weights, an empty band, a
/// measurement that is zero over the band, fewer than 2 M + 1 points in the band, M outside
/// 1..kMaxFitModes, bad iteration settings.
void validate(const FrfData& frf, const FitOptions& options);

/// Fits Eq. 1 with options.modes modes to the FRF (validated first). Deterministic.
/// Closely spaced modes are kept apart by the relocation (the data is scaled to the band's
/// geometric mean frequency and every basis column normalised before each solve). Modes whose
/// poles come out real are returned as overdamped modes (damping_ratio >= 1).
ModalFit fit_modal_model(const FrfData& frf, const FitOptions& options);

/// G(j 2 pi f) of a modal model (Eq. 1), evaluated directly.
std::complex<double> modal_response(const ModalModel& model, double frequency_hz);

/// Settings of estimate_frf_h1 beyond the segment length.
struct H1Options {
  double overlap = 0.5;  ///< fraction of a segment shared with the next one, [0, 0.9]
  /// Set FrfData::weights from the coherence: w = gamma / (|G| max(sqrt(1 - gamma^2), 0.01)),
  /// the inverse of the H1 estimate's standard deviation, floored at 1 % relative.
  bool coherence_weights = true;
};

/// Welch H1 estimate G = P_yx / P_xx from an excitation record: Hann-windowed segments of
/// `segment_length` samples (a power of two, 16..2^20, at most the record length), the
/// segment mean removed, averaged with the given overlap; coherence |P_yx|^2 / (P_xx P_yy).
/// Returns the bins 1 .. segment_length / 2 (f = k / (segment_length Ts)) whose input power is
/// non-negligible, with sample_time_s set: the estimate is of the sampled plant (input held by
/// a ZOH, output sampled), which fit_modal_model maps back to continuous time exactly. Throws
/// InvalidInput for: empty or mismatched records ("input", "output"), non-finite samples
/// ("output[17]"), sample_time_s <= 0, a bad segment length
/// ("segment_length"), a constant input ("input": no excitation).
FrfData estimate_frf_h1(const std::vector<double>& input, const std::vector<double>& output,
                        double sample_time_s, int segment_length, const H1Options& options = {});

/// The largest power of two <= samples / 4 (so at least 7 segments at 50 % overlap), >= 16.
int default_segment_length(std::size_t samples);

}  // namespace quell
