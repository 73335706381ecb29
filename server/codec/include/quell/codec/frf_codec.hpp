// Measured plants (C1 model types "frf" and "io_data") and FRF uploads as CSV text.
//
// A measured plant is fitted to a modal model of Eq. 1 when it is parsed
// (quell::fit_modal_model); plant_model_from_json then yields the fitted ModalModel, and
// parse_frf_plant also keeps the measurement and the fit quality for callers that store or plot
// them (POST /plants, GET /plants/{id}/frequency_response, quell identify).
//
// "frf":     {"type": "frf", "frequency_hz": [..], "real": [..], "imag": [..], "modes": M,
//             "band_hz": [lo, hi]?, "weights": [..]?, "unity_dc_gain": false?,
//             "sample_time_s": Ts?}  -- "magnitude_db" and "phase_deg" may replace real/imag;
//             sample_time_s marks a sampled FRF G(exp(j w Ts)) (fitted in z, inverse ZOH).
// "io_data": {"type": "io_data", "sample_time_s": Ts, "input": [..], "output": [..],
//             "modes": M, "segment_length": L?, "overlap": 0.5?, "band_hz": [lo, hi]?,
//             "unity_dc_gain": false?}  -- Welch H1 estimate with coherence, then the same fit.
// Field paths of errors are relative to the model object ("frequency_hz[5]", "band_hz").
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "quell/identify.hpp"

namespace quell::codec {

inline constexpr std::size_t kMaxFrfPoints = 1'000'000;        ///< "frequency_hz" and CSV rows
inline constexpr std::size_t kMaxIoSamples = 10'000'000;       ///< "input" / "output"
inline constexpr std::size_t kMaxCsvBytes = 64 * 1024 * 1024;  ///< FRF upload text

/// A measured plant after its fit.
struct FrfPlant {
  ModalModel fitted;    ///< the model used for compensation
  FrfData measurement;  ///< as given ("frf") or the H1 estimate ("io_data", with coherence)
  FitOptions options;   ///< modes, unity_dc_gain as requested
  FitQuality quality;   ///< of `fitted` against `measurement`
  std::string source;   ///< "frf" or "io_data"
};

/// True for a model object of type "frf" or "io_data" (anything else: false, no checks).
bool is_measured_model(const nlohmann::json& model);

/// A measured model read (for "io_data": H1-estimated) but not yet fitted, so that a caller
/// can bound the fit's cost first (POST /plants).
struct MeasuredModel {
  FrfData measurement;
  FitOptions options;
  std::string source;  ///< "frf" or "io_data"
};

/// Reads a "frf" or "io_data" model object (no fit; quell::validate not yet applied). Throws
/// InvalidInput.
MeasuredModel read_measured_model(const nlohmann::json& model);

/// A C1 plant object {"name"?, "model": measured} read as plant_from_json reads one, without
/// the fit. Field paths relative to the plant ("model.frequency_hz[3]", "name").
struct MeasuredPlantInput {
  std::string name;  ///< empty when not given
  MeasuredModel model;
};
MeasuredPlantInput read_measured_plant(const nlohmann::json& plant);

/// Points of `frf` inside its band_hz (all points without one): what a fit works on.
std::size_t points_in_band(const FrfData& frf);

/// Reads, validates and fits a "frf" or "io_data" model object. Throws InvalidInput.
FrfPlant parse_frf_plant(const nlohmann::json& model);

/// Fits an FRF (e.g. from frf_from_csv) and packages the result like parse_frf_plant.
FrfPlant fit_frf_plant(FrfData measurement, const FitOptions& options);

/// FitQuality -> {"method", "relative_rms_error", "weighted_rms_error", "band_hz", "points",
/// "iterations", "converged", "refinement_steps", "dc_gain", "per_mode": [{"frequency_hz",
/// "damping_ratio", "band_hz", "points", "relative_rms_error", "dc_gain"}]} for `model`'s modes;
/// with "coherence": {"min", "mean"} over the band when the measurement has one.
nlohmann::json fit_quality_to_json(const FrfPlant& plant);

/// FrfData -> {"frequency_hz", "real", "imag", "coherence"?, "weights"?, "sample_time_s"?}.
nlohmann::json frf_to_json(const FrfData& frf);

/// frf_to_json's object back to FrfData (a stored measurement). Throws InvalidInput naming
/// the field for wrong types or mismatched sizes; does not apply quell::validate.
FrfData frf_from_json(const nlohmann::json& object);

/// What quell identify prints: a C1 plant object {"name"?, "model": {"type": "modal", ...},
/// "fit": fit_quality_to_json}, plus "measurement": frf_to_json when asked. The output is a
/// valid C1 plant again (plant_from_json ignores "fit" and "measurement").
nlohmann::json identified_plant_to_json(const std::string& name, const FrfPlant& plant,
                                        bool include_measurement = false);

/// Columns of an FRF in CSV text.
enum class CsvColumns {
  kAuto,            ///< from the header; without one, frequency, real, imag
  kRealImag,        ///< frequency (Hz), real, imaginary
  kMagnitudePhase,  ///< frequency (Hz), magnitude (dB), phase (degrees)
};

/// CSV text -> FrfData. Separators: comma, semicolon, tab or blanks; '#' starts a comment line;
/// an optional header names the columns (frequency / freq / f, real / re, imag / imaginary / im,
/// magnitude / mag / magnitude_db / gain, phase / phase_deg; units in () or [] are ignored) and
/// may add weights and coherence columns. Errors name the line: field "line 7", problem
/// "column 2: expected a number, got 'x'"; frequencies must be > 0 and increase strictly.
FrfData frf_from_csv(std::string_view text, CsvColumns columns = CsvColumns::kAuto);

}  // namespace quell::codec
