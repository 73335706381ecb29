// GET /jobs/{id}/result with Accept: text/csv.
#include <algorithm>
#include <sstream>
#include <string>
#include <string_view>

#include "quell/service/plot.hpp"

namespace quell::service {
namespace {

/// A text field of RFC 4180 CSV: quoted when it holds a comma, quote or line break (quotes
/// doubled), and prefixed with ' when a spreadsheet would read it as a formula (OWASP "CSV
/// injection": = + - @ tab or CR first). Axis names are the only text a caller controls.
std::string csv_text(const std::string& text) {
  std::string field = text;
  if (!field.empty() && std::string_view("=+-@\t\r").find(field.front()) != std::string::npos)
    field.insert(field.begin(), '\'');
  if (field.find_first_of(",\"\r\n") == std::string::npos) return field;
  std::string quoted = "\"";
  for (char c : field) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + '"';
}

}  // namespace

std::string result_to_csv(const ResultSeries& result) {
  std::ostringstream csv;
  csv.precision(17);
  csv << 't';
  std::size_t samples = 0;
  for (const AxisSeries& axis : result.axes) {
    for (const char* column : {"_desired", "_command", "_predicted"})
      csv << ',' << csv_text(axis.name + column);
    samples = std::max(samples, axis.desired.size());
  }
  csv << "\r\n";  // RFC 4180 line breaks
  for (std::size_t k = 0; k < samples; ++k) {
    csv << static_cast<double>(k) * result.sample_time_s;
    for (const AxisSeries& axis : result.axes) {
      for (const auto* values : {&axis.desired, &axis.command, &axis.predicted}) {
        csv << ',';
        if (k < values->size()) csv << (*values)[k];
      }
    }
    csv << "\r\n";
  }
  return csv.str();
}

}  // namespace quell::service
