// Series derivation (differences, contour, spectrum) and decimation. Eigen lives here, away
// from the HTTP files, to keep their compile cost down.
#include "quell/service/plot.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <stdexcept>

#include <Eigen/Dense>
#include <unsupported/Eigen/FFT>

#include "quell/metrics.hpp"

namespace quell::service {
namespace {

using nlohmann::json;

std::vector<double> numbers(const json& axis, const char* key) {
  if (!axis.contains(key)) {
    throw std::runtime_error(std::string("the stored result has no '") + key + "' series");
  }
  return axis.at(key).get<std::vector<double>>();
}

Eigen::VectorXd to_eigen(const std::vector<double>& values) {
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

std::vector<double> to_vector(const Eigen::VectorXd& values) {
  return {values.data(), values.data() + values.size()};
}

std::vector<double> difference(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> out(std::min(a.size(), b.size()));
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = a[i] - b[i];
  return out;
}

std::vector<double> derivative(const std::vector<double>& x, double ts, int order) {
  Eigen::VectorXd values = to_eigen(x);
  // numpy.gradient needs two samples; a single-sample series has zero derivative.
  if (values.size() < 2) return std::vector<double>(x.size(), 0.0);
  for (int i = 0; i < order; ++i) values = quell::gradient(values, ts);
  return to_vector(values);
}

std::vector<double> time_axis(std::size_t samples, double ts) {
  std::vector<double> t(samples);
  for (std::size_t k = 0; k < samples; ++k) t[k] = static_cast<double>(k) * ts;
  return t;
}

// Single-sided amplitude spectrum 2|X_k|/N, k = 0..N/2 (DC not doubled).
std::vector<double> amplitude_spectrum(const std::vector<double>& signal) {
  if (signal.empty()) return {};
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> bins;
  fft.fwd(bins, signal);
  const std::size_t n = signal.size();
  std::vector<double> amplitude(n / 2 + 1);
  for (std::size_t k = 0; k < amplitude.size(); ++k) {
    amplitude[k] = std::abs(bins[k]) / static_cast<double>(n) * (k == 0 ? 1.0 : 2.0);
  }
  return amplitude;
}

std::vector<double> contour(const ResultSeries& result, bool compensated) {
  const std::size_t samples = result.axes.front().desired.size();
  Eigen::MatrixXd path(static_cast<Eigen::Index>(samples),
                       static_cast<Eigen::Index>(result.axes.size()));
  Eigen::MatrixXd points = path;
  for (std::size_t a = 0; a < result.axes.size(); ++a) {
    const AxisSeries& axis = result.axes[a];
    const auto& output = compensated ? axis.predicted : axis.uncompensated;
    if (axis.desired.size() != samples || output.size() != samples) {
      throw std::invalid_argument("axes have different sample counts");
    }
    path.col(static_cast<Eigen::Index>(a)) = to_eigen(axis.desired);
    points.col(static_cast<Eigen::Index>(a)) = to_eigen(output);
  }
  return to_vector(quell::contour_errors(path, points));
}

}  // namespace

ResultSeries series_from_result(const json& result) {
  ResultSeries series;
  series.sample_time_s = result.at("sample_time_s").get<double>();
  for (const json& axis : result.at("axes")) {
    series.axes.push_back({.name = axis.at("name").get<std::string>(),
                           .desired = numbers(axis, "desired"),
                           .command = numbers(axis, "command"),
                           .predicted = numbers(axis, "predicted_output"),
                           .uncompensated = numbers(axis, "uncompensated_output")});
  }
  for (const json& group : result.value("coupled", json::array()))
    for (const json& term : group.value("cross_coupling", json::array()))
      series.coupling.push_back({.output = term.at("output").get<std::string>(),
                                 .input = term.at("input").get<std::string>(),
                                 .values = numbers(term, "series")});
  return series;
}

const std::vector<std::string_view>& plot_series_names() {
  static const std::vector<std::string_view> names{
      "desired", "command",  "predicted",    "uncompensated", "error",
      "contour", "velocity", "acceleration", "spectrum",      "coupling"};
  return names;
}

std::optional<PlotData> make_plot(const ResultSeries& result, std::string_view series,
                                  std::size_t max_points) {
  if (std::find(plot_series_names().begin(), plot_series_names().end(), series) ==
      plot_series_names().end()) {
    return std::nullopt;
  }
  const double ts = result.sample_time_s;
  PlotData plot;
  plot.series = std::string(series);
  plot.x_name = "t";
  const std::size_t samples = result.axes.empty() ? 0 : result.axes.front().desired.size();
  plot.x = time_axis(samples, ts);

  if (series == "contour") {
    if (result.axes.size() < 2) throw std::invalid_argument("contour needs a job with 2+ axes");
    plot.y_label = "contour error (position units)";
    plot.lines.push_back({.name = "contour",
                          .values = contour(result, true),
                          .uncompensated = contour(result, false)});
  } else if (series == "coupling") {
    if (result.coupling.empty())
      throw std::invalid_argument("coupling needs a job with a coupled group (C2 coupled)");
    plot.y_label = "cross-coupling G_ij N p_j (position units)";
    for (const CouplingSeries& term : result.coupling)
      plot.lines.push_back({.name = term.output + " from " + term.input,
                            .values = term.values,
                            .output = term.output,
                            .input = term.input});
  } else if (series == "spectrum") {
    plot.x_name = "frequency_hz";
    plot.y_label = "output acceleration amplitude (units/s^2)";
    plot.x.clear();
    const double df = samples > 0 ? 1.0 / (static_cast<double>(samples) * ts) : 0.0;
    for (std::size_t k = 0; k < samples / 2 + 1 && samples > 0; ++k) {
      plot.x.push_back(static_cast<double>(k) * df);
    }
    for (const AxisSeries& axis : result.axes) {
      plot.lines.push_back(
          {.name = axis.name,
           .values = amplitude_spectrum(derivative(axis.predicted, ts, 2)),
           .uncompensated = amplitude_spectrum(derivative(axis.uncompensated, ts, 2))});
    }
  } else {
    for (const AxisSeries& axis : result.axes) {
      PlotLine line{.name = axis.name};
      if (series == "desired") {
        line.values = axis.desired;
      } else if (series == "command") {
        line.values = axis.command;
      } else if (series == "predicted") {
        line.values = axis.predicted;
      } else if (series == "uncompensated") {
        line.values = axis.uncompensated;
      } else if (series == "error") {
        line.values = difference(axis.desired, axis.predicted);
        line.uncompensated = difference(axis.desired, axis.uncompensated);
      } else {
        const int order = series == "velocity" ? 1 : 2;
        line.values = derivative(axis.command, ts, order);
        line.uncompensated = derivative(axis.desired, ts, order);
      }
      plot.lines.push_back(std::move(line));
    }
    if (series == "velocity") {
      plot.y_label = "command velocity (units/s)";
    } else if (series == "acceleration") {
      plot.y_label = "command acceleration (units/s^2)";
    } else if (series == "error") {
      plot.y_label = "tracking error (position units)";
    } else {
      plot.y_label = std::string(series) + " position (units)";
    }
  }
  plot.source_points = plot.x.size();
  decimate_min_max(plot, max_points);
  return plot;
}

void decimate_min_max(PlotData& plot, std::size_t max_points) {
  const std::size_t n = plot.x.size();
  max_points = std::max<std::size_t>(max_points, 2);
  if (n <= max_points) return;
  const std::size_t buckets = max_points / 2;
  // Bucket b covers [b * n / buckets, (b + 1) * n / buckets): sizes differ by at most one.
  auto bounds = [&](std::size_t b) { return std::pair{b * n / buckets, (b + 1) * n / buckets}; };
  auto reduce = [&](const std::vector<double>& values) {
    if (values.size() != n) return values;  // not sampled on x (never happens for our series)
    std::vector<double> out;
    out.reserve(2 * buckets);
    for (std::size_t b = 0; b < buckets; ++b) {
      const auto [begin, end] = bounds(b);
      const auto first = values.begin() + static_cast<std::ptrdiff_t>(begin);
      const auto last = values.begin() + static_cast<std::ptrdiff_t>(end);
      const auto [lowest, highest] = std::minmax_element(first, last);
      // In the order they occur, so a falling edge stays a falling edge.
      if (lowest <= highest) {
        out.push_back(*lowest);
        out.push_back(*highest);
      } else {
        out.push_back(*highest);
        out.push_back(*lowest);
      }
    }
    return out;
  };
  std::vector<double> x;
  x.reserve(2 * buckets);
  for (std::size_t b = 0; b < buckets; ++b) {
    const auto [begin, end] = bounds(b);
    x.push_back(plot.x[begin]);
    x.push_back(plot.x[end - 1]);
  }
  for (PlotLine& line : plot.lines) {
    line.values = reduce(line.values);
    if (!line.uncompensated.empty()) line.uncompensated = reduce(line.uncompensated);
  }
  plot.x = std::move(x);
  plot.decimated = true;
}

json plot_to_json(const PlotData& plot) {
  json axes = json::array();
  for (const PlotLine& line : plot.lines) {
    json object = {{"name", line.name}, {"values", line.values}};
    if (!line.uncompensated.empty()) object["uncompensated"] = line.uncompensated;
    if (!line.output.empty()) object["output"] = line.output;
    if (!line.input.empty()) object["input"] = line.input;
    axes.push_back(std::move(object));
  }
  return {{"series", plot.series},   {plot.x_name, plot.x},
          {"x", plot.x_name},        {"y_label", plot.y_label},
          {"axes", std::move(axes)}, {"source_points", plot.source_points},
          {"points", plot.x.size()}, {"decimated", plot.decimated}};
}

}  // namespace quell::service
