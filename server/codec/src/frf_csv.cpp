// FRF uploads as CSV text: frequency, real, imag or frequency, magnitude (dB), phase (deg).
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "quell/codec/frf_codec.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

enum class Column { kFrequency, kReal, kImag, kMagnitudeDb, kPhaseDeg, kWeight, kCoherence };

std::string line_field(std::size_t line) {
  return "line " + std::to_string(line);
}

// Splits on commas, semicolons, tabs or runs of blanks.
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> cells;
  const bool delimited = line.find_first_of(",;\t") != std::string_view::npos;
  std::size_t start = 0;
  while (start <= line.size()) {
    std::size_t end = delimited ? line.find_first_of(",;\t", start) : line.find(' ', start);
    if (end == std::string_view::npos) end = line.size();
    std::string_view cell = line.substr(start, end - start);
    while (!cell.empty() && std::isspace(static_cast<unsigned char>(cell.front()))) {
      cell.remove_prefix(1);
    }
    while (!cell.empty() && std::isspace(static_cast<unsigned char>(cell.back()))) {
      cell.remove_suffix(1);
    }
    if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') {
      cell = cell.substr(1, cell.size() - 2);
    }
    if (delimited || !cell.empty()) cells.push_back(cell);
    start = end + 1;
  }
  return cells;
}

std::optional<double> to_number(std::string_view cell) {
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);
  double value = 0;
  const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
  if (error != std::errc() || end != cell.data() + cell.size() || cell.empty()) return std::nullopt;
  return value;
}

// "Magnitude (dB)" -> "magnitude": lower case, units in () or [] and separators dropped.
std::string header_key(std::string_view cell) {
  std::string key;
  int depth = 0;
  for (const char c : cell) {
    if (c == '(' || c == '[') ++depth;
    if (depth == 0 && std::isalnum(static_cast<unsigned char>(c))) {
      key += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    }
    if ((c == ')' || c == ']') && depth > 0) --depth;
  }
  return key;
}

std::optional<Column> column_of(const std::string& key) {
  const auto is = [&](std::initializer_list<const char*> names) {
    return std::any_of(names.begin(), names.end(), [&](const char* n) { return key == n; });
  };
  if (is({"frequency", "frequencyhz", "freq", "freqhz", "f", "hz"})) return Column::kFrequency;
  if (is({"real", "re", "realpart"})) return Column::kReal;
  if (is({"imag", "imaginary", "im", "imagpart", "imaginarypart"})) return Column::kImag;
  if (is({"magnitude", "magnitudedb", "mag", "magdb", "gain", "gaindb", "amplitudedb", "db"})) {
    return Column::kMagnitudeDb;
  }
  if (is({"phase", "phasedeg", "phasedegrees", "ph", "deg"})) return Column::kPhaseDeg;
  if (is({"weight", "weights", "w"})) return Column::kWeight;
  if (is({"coherence", "coh", "gamma2"})) return Column::kCoherence;
  return std::nullopt;
}

}  // namespace

FrfData frf_from_csv(std::string_view text, CsvColumns columns) {
  if (text.size() > kMaxCsvBytes) {
    throw InvalidInput("", "CSV text of " + std::to_string(text.size()) +
                               " bytes is larger than the maximum " + std::to_string(kMaxCsvBytes));
  }
  std::vector<Column> layout;
  if (columns == CsvColumns::kMagnitudePhase) {
    layout = {Column::kFrequency, Column::kMagnitudeDb, Column::kPhaseDeg};
  } else if (columns == CsvColumns::kRealImag) {
    layout = {Column::kFrequency, Column::kReal, Column::kImag};
  }
  FrfData frf;
  std::vector<double> magnitude_db, phase_deg;
  bool polar = columns == CsvColumns::kMagnitudePhase;
  bool first_row = true;
  std::size_t line_number = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_number == 1 && line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);  // BOM
    const auto first = line.find_first_not_of(" \t");
    if (first == std::string_view::npos || line[first] == '#') continue;
    const std::vector<std::string_view> cells = split(line);
    // Only other white space (form feeds, vertical tabs): a blank line too (found by fuzzing).
    if (cells.empty()) continue;
    if (first_row) {
      first_row = false;
      if (!to_number(cells.front())) {
        // A header: it decides the layout unless the caller fixed one.
        std::vector<Column> named;
        for (std::size_t c = 0; c < cells.size(); ++c) {
          const auto column = column_of(header_key(cells[c]));
          if (!column) {
            throw InvalidInput(line_field(line_number),
                               "column " + std::to_string(c + 1) + ": unknown header '" +
                                   std::string(cells[c]) +
                                   "' (expected frequency, real, imag or frequency, magnitude_db, "
                                   "phase_deg; optional weight, coherence)");
          }
          named.push_back(*column);
        }
        if (layout.empty()) layout = named;
        continue;
      }
    }
    if (layout.empty()) layout = {Column::kFrequency, Column::kReal, Column::kImag};
    if (cells.size() != layout.size()) {
      throw InvalidInput(line_field(line_number), "has " + std::to_string(cells.size()) +
                                                      " columns, expected " +
                                                      std::to_string(layout.size()));
    }
    if (frf.frequency_hz.size() >= kMaxFrfPoints) {
      throw InvalidInput(line_field(line_number),
                         "more than the maximum of " + std::to_string(kMaxFrfPoints) + " rows");
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const auto value = to_number(cells[c]);
      if (!value || !std::isfinite(*value)) {
        throw InvalidInput(line_field(line_number), "column " + std::to_string(c + 1) +
                                                        ": expected a number, got '" +
                                                        std::string(cells[c]) + "'");
      }
      switch (layout[c]) {
        case Column::kFrequency:
          if (!(*value > 0)) {
            throw InvalidInput(line_field(line_number),
                               "column " + std::to_string(c + 1) + ": frequency must be > 0 Hz");
          }
          if (!frf.frequency_hz.empty() && *value <= frf.frequency_hz.back()) {
            throw InvalidInput(line_field(line_number),
                               "column " + std::to_string(c + 1) +
                                   ": frequencies must increase strictly from row to row");
          }
          frf.frequency_hz.push_back(*value);
          break;
        case Column::kReal:
          frf.real.push_back(*value);
          break;
        case Column::kImag:
          frf.imag.push_back(*value);
          break;
        case Column::kMagnitudeDb:
          magnitude_db.push_back(*value);
          polar = true;
          break;
        case Column::kPhaseDeg:
          phase_deg.push_back(*value);
          polar = true;
          break;
        case Column::kWeight:
          frf.weights.push_back(*value);
          break;
        case Column::kCoherence:
          frf.coherence.push_back(*value);
          break;
      }
    }
  }
  const std::size_t n = frf.frequency_hz.size();
  if (n == 0) throw InvalidInput("", "the CSV text has no data rows");
  if (polar) {
    if (!frf.real.empty() || !frf.imag.empty()) {
      throw InvalidInput("", "give either real and imag or magnitude and phase columns, not both");
    }
    if (magnitude_db.size() != n || phase_deg.size() != n) {
      throw InvalidInput("", "the CSV text needs both a magnitude (dB) and a phase (deg) column");
    }
    for (std::size_t k = 0; k < n; ++k) {
      const std::complex<double> g =
          std::polar(std::pow(10.0, magnitude_db[k] / 20), phase_deg[k] * std::numbers::pi / 180);
      frf.real.push_back(g.real());
      frf.imag.push_back(g.imag());
    }
  } else if (frf.real.size() != n || frf.imag.size() != n) {
    throw InvalidInput("", "the CSV text needs a frequency, a real and an imag column");
  }
  return frf;
}

}  // namespace quell::codec
