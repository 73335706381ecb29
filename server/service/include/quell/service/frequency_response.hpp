// GET /plants/{id}/frequency_response: Bode data and the pole-zero map of a stored plant, and
// the measurement of an identified one.
#pragma once

#include <cstddef>

#include <nlohmann/json.hpp>

#include "quell/identify.hpp"
#include "quell/plant.hpp"

namespace quell::service {

/// {"frequency_hz", "magnitude_db", "phase_deg" (unwrapped), "poles", "zeros",
///  "non_minimum_phase_zeros" ([re, im] pairs), "dc_gain", "stable", "discrete"}.
/// `points` frequencies log-spaced over [f_min, f_max] (f_min > 0, f_max > f_min, points >= 2).
/// Throws quell::InvalidInput naming "f_min", "f_max" or "points"; a discrete plant refuses
/// f_max above its Nyquist frequency.
nlohmann::json frequency_response_json(const PlantModel& model, double f_min, double f_max,
                                       std::size_t points);

/// The measured points of `frf` within [f_min, f_max] for the Bode overlay: {"frequency_hz",
/// "magnitude_db", "phase_deg", "real", "imag", "coherence"? (H1 estimates), "points",
/// "source_points" (in the range), "decimated"}; every k-th point when more than
/// `max_points` are in range. The phase is unwrapped and shifted by a multiple of 360 degrees
/// onto the branch of `model_response` (frequency_response_json's answer) at the first point.
nlohmann::json measurement_response_json(const FrfData& frf, const nlohmann::json& model_response,
                                         double f_min, double f_max, std::size_t max_points);

}  // namespace quell::service
