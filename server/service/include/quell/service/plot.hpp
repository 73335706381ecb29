// Plot data for the dashboard: series derived from a stored C3 result, decimated so that a
// browser draws thousands of points instead of millions, with every peak kept.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

namespace quell::service {

/// The sampled series of one axis, read back from a C3 result with all series.
struct AxisSeries {
  std::string name;
  std::vector<double> desired;        ///< with the settle hold
  std::vector<double> command;        ///< x_dm*
  std::vector<double> predicted;      ///< plant response to the command
  std::vector<double> uncompensated;  ///< plant response to the desired itself
};

/// A cross-coupling term of a coupled group (C3 coupled[].cross_coupling[]): output `output`'s
/// response to the compensated command of input `input`, G_ij N p_j.
struct CouplingSeries {
  std::string output;
  std::string input;
  std::vector<double> values;  ///< one per sample, position units
};

struct ResultSeries {
  double sample_time_s = 0;
  std::vector<AxisSeries> axes;
  std::vector<CouplingSeries> coupling;  ///< every group's terms, in the result's order
};

/// Throws std::runtime_error when the result lacks a series (a result stored without them).
ResultSeries series_from_result(const nlohmann::json& result);

/// One curve: `values` is the compensated one, `uncompensated` (may be empty) the same
/// quantity without compensation, for comparison.
struct PlotLine {
  std::string name;
  std::vector<double> values;
  std::vector<double> uncompensated;
  std::string output;  ///< coupling only: the output axis i of G_ij N p_j
  std::string input;   ///< coupling only: the input axis j
};

struct PlotData {
  std::string series;   ///< "command", "spectrum", ...
  std::string x_name;   ///< "t" (s) or "frequency_hz"
  std::string y_label;  ///< axis label with unit
  std::vector<double> x;
  std::vector<PlotLine> lines;
  std::size_t source_points = 0;  ///< points before decimation
  bool decimated = false;
};

/// The series names accepted by make_plot, in the order the API documents them.
const std::vector<std::string_view>& plot_series_names();

/// Builds `series` from the result and decimates it to at most `max_points` x values (>= 2).
/// Returns nullopt for an unknown series name; throws std::invalid_argument when the series
/// does not apply (contour of a one-axis job, coupling of a job without coupled groups).
///
/// Series: desired, command, predicted, uncompensated (positions); error (desired - output,
/// compensated and uncompensated); contour (distance of the output to the desired path, 2+
/// axes); velocity, acceleration (of the command, the uncompensated command being the desired
/// itself); spectrum (amplitude spectrum of the output's acceleration, before and after);
/// coupling (each coupled group's cross-coupling terms G_ij N p_j, i != j, one line each,
/// named "<output> from <input>").
std::optional<PlotData> make_plot(const ResultSeries& result, std::string_view series,
                                  std::size_t max_points);

/// Min/max decimation: the samples are split into max_points / 2 buckets of consecutive
/// samples, and each bucket contributes its minimum and maximum (in the order they occur) at
/// the bucket's first and last x. Extremes therefore survive exactly. No-op when x.size() <=
/// max_points.
void decimate_min_max(PlotData& plot, std::size_t max_points);

/// {"series", "<x_name>": [...], "axes": [{"name", "values", "uncompensated"?, "output"?,
/// "input"?}], ...}.
nlohmann::json plot_to_json(const PlotData& plot);

/// A self-contained SVG line chart (axes, ticks, labels, legend) of the plot.
std::string plot_to_svg(const PlotData& plot, const std::string& title);

/// CSV with columns t, then per axis <name>_desired, <name>_command, <name>_predicted.
std::string result_to_csv(const ResultSeries& result);

}  // namespace quell::service
