// write_gcode: greedy decimation by time-interpolated chord error, then the G1 text.
#include "quell/gcode_writer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <stdexcept>

namespace quell {
namespace {

/// "%.*f" with at least min_decimals and enough decimals for `significant` digits (G-code
/// has no exponents).
std::string format_number(double value, int min_decimals, int significant = 7) {
  const double magnitude = std::abs(value);
  int decimals = min_decimals;
  if (magnitude > 0) {
    decimals = std::max(min_decimals,
                        significant - 1 - static_cast<int>(std::floor(std::log10(magnitude))));
  }
  decimals = std::min(decimals, 12);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

void append_number(std::string& out, double value, int min_decimals, int significant = 7) {
  out += format_number(value, min_decimals, significant);
}

/// Positions are written with 6 decimals (1 nm); lengths and F come from what is written, so
/// that a reader's length / F is the intended time.
constexpr int kPositionDecimals = 6;
double as_written(double position) {
  return std::strtod(format_number(position, kPositionDecimals).c_str(), nullptr);
}

struct Deviation {
  double xyz = 0;
  double e = 0;
};

/// Largest deviation of samples i+1..j-1 from the time interpolation between i and j.
Deviation deviation(const GcodeWriterInput& in, std::size_t i, std::size_t j) {
  Deviation d;
  const double span = static_cast<double>(j - i);
  for (std::size_t k = i + 1; k < j; ++k) {
    const double f = static_cast<double>(k - i) / span;
    double d2 = 0;
    for (const GcodeAxisSeries& axis : in.axes) {
      const auto a = static_cast<Eigen::Index>(i), b = static_cast<Eigen::Index>(j),
                 c = static_cast<Eigen::Index>(k);
      const double miss =
          axis.position(a) + f * (axis.position(b) - axis.position(a)) - axis.position(c);
      if (axis.letter == 'E') {
        d.e = std::max(d.e, std::abs(miss));
      } else {
        d2 += miss * miss;
      }
    }
    d.xyz = std::max(d.xyz, std::sqrt(d2));
  }
  return d;
}

}  // namespace

std::string write_gcode(const GcodeWriterInput& in, GcodeWriterSummary* summary) {
  if (in.axes.empty()) throw std::invalid_argument("write_gcode: no axes");
  const auto n = static_cast<std::size_t>(in.axes.front().position.size());
  for (const GcodeAxisSeries& axis : in.axes)
    if (static_cast<std::size_t>(axis.position.size()) != n)
      throw std::invalid_argument("write_gcode: axes of different lengths");
  if (!(in.chord_tolerance_mm > 0)) throw std::invalid_argument("write_gcode: tolerance <= 0");
  if (n == 0) throw std::invalid_argument("write_gcode: no samples");
  std::set<std::size_t> forced;
  for (const auto& [sample, text] : in.passthrough) forced.insert(std::min(sample, n - 1));
  // Segment ends: from each end, the farthest next sample (up to max_span) whose segment
  // keeps every sample between within the tolerance; never across a forced sample.
  std::vector<std::size_t> ends{0};
  GcodeWriterSummary local;
  while (ends.back() + 1 < n) {
    const std::size_t i = ends.back();
    std::size_t best = i + 1;
    const auto next_forced = forced.upper_bound(i);
    const std::size_t limit = std::min(
        {n - 1, i + in.max_span_samples, next_forced == forced.end() ? n - 1 : *next_forced});
    for (std::size_t j = i + 2; j <= limit; ++j) {
      const Deviation d = deviation(in, i, j);
      if (d.xyz > in.chord_tolerance_mm || d.e > in.chord_tolerance_mm) break;
      best = j;
      local.max_deviation_mm = std::max({local.max_deviation_mm, d.xyz, d.e});
    }
    ends.push_back(best);
  }
  std::string out;
  for (const std::string& line : in.header) out += "; " + line + "\n";
  out += "G21 ; millimetres\nG90 ; absolute positions\nM82 ; absolute E\n";
  const auto at = [&](const GcodeAxisSeries& axis, std::size_t k) {
    return as_written(axis.position(static_cast<Eigen::Index>(k)));
  };
  std::string start = "G0";
  for (const GcodeAxisSeries& axis : in.axes) {
    if (axis.letter == 'E') continue;
    start += ' ';
    start += axis.letter;
    append_number(start, at(axis, 0), kPositionDecimals);
  }
  out += start + " ; the first sample (where the plan starts)\n";
  for (const GcodeAxisSeries& axis : in.axes) {
    if (axis.letter != 'E') continue;
    out += "G92 E";
    append_number(out, at(axis, 0), kPositionDecimals);
    out += '\n';
  }
  auto command = in.passthrough.begin();
  const auto emit_due = [&](std::size_t sample) {
    for (; command != in.passthrough.end() && std::min(command->first, n - 1) <= sample; ++command)
      out += command->second + "\n";
  };
  emit_due(0);
  for (std::size_t s = 1; s < ends.size(); ++s) {
    const std::size_t i = ends[s - 1], j = ends[s];
    const double dt = static_cast<double>(j - i) * in.sample_time_s;
    double xyz2 = 0, de = 0;
    for (const GcodeAxisSeries& axis : in.axes) {
      const double d = at(axis, j) - at(axis, i);
      if (axis.letter == 'E') {
        de = std::max(de, std::abs(d));
      } else {
        xyz2 += d * d;
      }
    }
    const double length = std::sqrt(xyz2);
    if (length == 0 && de == 0) {
      out += "G4 P";
      append_number(out, dt * 1000, 3);
      out += '\n';
      ++local.dwells;
    } else {
      std::string line = "G1";
      for (const GcodeAxisSeries& axis : in.axes) {
        if (at(axis, j) == at(axis, i)) continue;
        line += ' ';
        line += axis.letter;
        append_number(line, at(axis, j), kPositionDecimals);
      }
      line += " F";
      append_number(line, 60 * (length > 0 ? length : de) / dt, 3, 12);
      out += line + '\n';
      ++local.moves;
    }
    emit_due(j);
  }
  emit_due(n);
  if (summary) *summary = local;
  return out;
}

}  // namespace quell
