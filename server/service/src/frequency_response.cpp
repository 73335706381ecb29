#include "quell/service/frequency_response.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "quell/error.hpp"

namespace quell::service {
namespace {

using nlohmann::json;

json pairs(const std::vector<std::complex<double>>& roots) {
  json out = json::array();
  for (const auto& root : roots) out.push_back({root.real(), root.imag()});
  return out;
}

}  // namespace

json frequency_response_json(const PlantModel& model, double f_min, double f_max,
                             std::size_t points) {
  if (!(f_min > 0) || !std::isfinite(f_min)) {
    throw InvalidInput("f_min", "must be a finite number > 0 (frequencies are log-spaced)");
  }
  if (!(f_max > f_min) || !std::isfinite(f_max)) {
    throw InvalidInput("f_max", "must be a finite number > f_min");
  }
  if (points < 2) throw InvalidInput("points", "must be at least 2");
  const LinearSystem system = to_state_space(model);
  if (system.is_discrete()) {
    const double nyquist = 0.5 / *system.sample_time_s;
    if (f_max > nyquist) {
      throw InvalidInput("f_max", "must not exceed the discrete plant's Nyquist frequency " +
                                      std::to_string(nyquist) + " Hz");
    }
  }
  json frequency = json::array(), magnitude = json::array(), phase = json::array();
  const double log_ratio = std::log(f_max / f_min);
  double previous = 0;
  double unwrap = 0;
  for (std::size_t i = 0; i < points; ++i) {
    const double f =
        f_min * std::exp(log_ratio * static_cast<double>(i) / static_cast<double>(points - 1));
    const std::complex<double> g = quell::frequency_response(system, f);
    double angle = std::arg(g) * 180.0 / std::numbers::pi;
    // Unwrap: keep consecutive phases within 180 degrees of each other.
    if (i > 0) {
      while (angle + unwrap - previous > 180.0) unwrap -= 360.0;
      while (angle + unwrap - previous < -180.0) unwrap += 360.0;
    }
    previous = angle + unwrap;
    frequency.push_back(f);
    magnitude.push_back(20.0 * std::log10(std::abs(g)));
    phase.push_back(previous);
  }
  const PlantAnalysis analysis = analyze(system);
  json out = {{"frequency_hz", std::move(frequency)},
              {"magnitude_db", std::move(magnitude)},
              {"phase_deg", std::move(phase)},
              {"poles", pairs(analysis.poles)},
              {"zeros", pairs(analysis.zeros)},
              {"non_minimum_phase_zeros", pairs(analysis.non_minimum_phase_zeros)},
              {"dc_gain", std::isfinite(analysis.dc_gain) ? json(analysis.dc_gain) : json(nullptr)},
              {"stable", analysis.stable},
              {"discrete", system.is_discrete()}};
  if (system.is_discrete()) out["sample_time_s"] = *system.sample_time_s;
  return out;
}

namespace {

// The model's unwrapped phase at f, interpolated linearly in log f between its grid points.
double model_phase_at(const json& model_response, double f) {
  const auto& fs = model_response.at("frequency_hz");
  const auto& phase = model_response.at("phase_deg");
  const std::size_t n = fs.size();
  if (n == 0) return 0;
  if (f <= fs[0].get<double>()) return phase[0].get<double>();
  for (std::size_t i = 1; i < n; ++i) {
    const double f1 = fs[i].get<double>();
    if (f <= f1) {
      const double f0 = fs[i - 1].get<double>();
      const double w = std::log(f / f0) / std::log(f1 / f0);
      return (1 - w) * phase[i - 1].get<double>() + w * phase[i].get<double>();
    }
  }
  return phase[n - 1].get<double>();
}

}  // namespace

json measurement_response_json(const FrfData& frf, const json& model_response, double f_min,
                               double f_max, std::size_t max_points) {
  std::vector<std::size_t> in_range;
  for (std::size_t k = 0; k < frf.frequency_hz.size(); ++k) {
    if (frf.frequency_hz[k] >= f_min && frf.frequency_hz[k] <= f_max) in_range.push_back(k);
  }
  const std::size_t source_points = in_range.size();
  const std::size_t stride = max_points == 0 ? 1 : (source_points + max_points - 1) / max_points;
  json frequency = json::array(), magnitude = json::array(), phase = json::array();
  json real = json::array(), imag = json::array(), coherence = json::array();
  const bool has_coherence = frf.coherence.size() == frf.frequency_hz.size();
  double previous = 0, unwrap = 0;
  bool first = true;
  for (std::size_t i = 0; i < source_points; i += std::max<std::size_t>(stride, 1)) {
    const std::size_t k = in_range[i];
    const std::complex<double> g(frf.real[k], frf.imag[k]);
    const double angle = std::arg(g) * 180.0 / std::numbers::pi;
    if (first) {
      // Onto the model's branch: the two curves of the Bode plot then overlay.
      const double target = model_phase_at(model_response, frf.frequency_hz[k]);
      unwrap = 360.0 * std::round((target - angle) / 360.0);
      first = false;
    } else {
      while (angle + unwrap - previous > 180.0) unwrap -= 360.0;
      while (angle + unwrap - previous < -180.0) unwrap += 360.0;
    }
    previous = angle + unwrap;
    frequency.push_back(frf.frequency_hz[k]);
    const double abs = std::abs(g);
    magnitude.push_back(abs > 0 ? json(20.0 * std::log10(abs)) : json(nullptr));
    phase.push_back(previous);
    real.push_back(frf.real[k]);
    imag.push_back(frf.imag[k]);
    if (has_coherence) coherence.push_back(frf.coherence[k]);
  }
  const std::size_t points = frequency.size();
  json out = {{"frequency_hz", std::move(frequency)},
              {"magnitude_db", std::move(magnitude)},
              {"phase_deg", std::move(phase)},
              {"real", std::move(real)},
              {"imag", std::move(imag)},
              {"points", points},
              {"source_points", source_points},
              {"decimated", points < source_points}};
  if (has_coherence) out["coherence"] = std::move(coherence);
  if (frf.sample_time_s) out["sample_time_s"] = *frf.sample_time_s;
  return out;
}

}  // namespace quell::service
