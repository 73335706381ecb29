// C7 measurements as CSV text: a header row ("t,x,y" or "t,x.output,x.command,...") and one
// row per sample; the rest of C7 comes as query parameters.
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "quell/codec/limits.hpp"
#include "quell/codec/measurement_codec.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

std::string line_field(std::size_t line) {
  return "line " + std::to_string(line);
}

std::string_view trim(std::string_view cell) {
  while (!cell.empty() && (cell.front() == ' ' || cell.front() == '\t')) cell.remove_prefix(1);
  while (!cell.empty() && (cell.back() == ' ' || cell.back() == '\t' || cell.back() == '\r')) {
    cell.remove_suffix(1);
  }
  if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') {
    cell = cell.substr(1, cell.size() - 2);
  }
  return cell;
}

// Commas, semicolons or tabs separate cells.
std::vector<std::string_view> split(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  for (;;) {
    const std::size_t end = line.find_first_of(",;\t", start);
    cells.push_back(trim(line.substr(start, end == std::string_view::npos ? end : end - start)));
    if (end == std::string_view::npos) break;
    start = end + 1;
  }
  return cells;
}

// Non-finite values ("nan", "inf") are parsed here and refused later by their JSON path.
std::optional<double> to_number(std::string_view cell) {
  if (!cell.empty() && cell.front() == '+') cell.remove_prefix(1);
  double value = 0;
  const auto [end, error] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
  if (cell.empty() || error != std::errc() || end != cell.data() + cell.size()) return std::nullopt;
  return value;
}

const std::string* query_value(const std::map<std::string, std::string>& query,
                               const std::string& key) {
  const auto found = query.find(key);
  return found == query.end() ? nullptr : &found->second;
}

double query_number(const std::map<std::string, std::string>& query, const std::string& key) {
  const auto value = to_number(*query_value(query, key));
  if (!value || !std::isfinite(*value)) {
    throw InvalidInput(key, "expected a finite number, got '" + *query_value(query, key) + "'");
  }
  return *value;
}

// Where a column's values go: axis index, and output (false) or command (true).
struct ColumnTarget {
  bool time = false;
  std::size_t axis = 0;
  bool command = false;
};

void check_finite(const Eigen::VectorXd& values, const std::string& field) {
  for (Eigen::Index k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values[k])) {
      throw InvalidInput(field + "[" + std::to_string(k) + "]", "must be a finite number");
    }
  }
}

}  // namespace

MeasurementInput measurement_from_csv(std::string_view text,
                                      const std::map<std::string, std::string>& query) {
  MeasurementInput input;
  std::optional<MeasuredQuantity> quantity;
  if (const std::string* name = query_value(query, "quantity")) {
    quantity = measured_quantity_from_string(*name);
    if (!quantity) {
      throw InvalidInput("quantity",
                         "unknown quantity '" + *name + "' (allowed: position, acceleration)");
    }
  }
  if (const std::string* delay = query_value(query, "delay_samples")) {
    long value = -1;
    const auto [end, error] = std::from_chars(delay->data(), delay->data() + delay->size(), value);
    if (error != std::errc() || end != delay->data() + delay->size() || value < 0) {
      throw InvalidInput("delay_samples", "expected a whole number >= 0, got '" + *delay + "'");
    }
    input.delay_samples = value;
  }
  if (const std::string* update = query_value(query, "update_plants")) {
    if (*update == "true" || *update == "1") {
      input.update_plants = true;
    } else if (*update == "false" || *update == "0") {
      input.update_plants = false;
    } else {
      throw InvalidInput("update_plants", "expected true or false, got '" + *update + "'");
    }
  }
  if (const std::string* job_id = query_value(query, "job_id")) input.job_id = *job_id;

  // Header: the columns, and which axis each one fills.
  std::size_t line_number = 0;
  std::size_t position = 0;
  auto next_line = [&]() -> std::optional<std::string_view> {
    while (position < text.size()) {
      std::size_t end = text.find('\n', position);
      if (end == std::string_view::npos) end = text.size();
      const std::string_view line = text.substr(position, end - position);
      position = end + 1;
      ++line_number;
      if (!trim(line).empty()) return line;
    }
    return std::nullopt;
  };
  const auto header = next_line();
  if (!header) throw InvalidInput("", "the CSV body is empty (expected a header row)");
  const std::size_t header_line = line_number;
  std::vector<ColumnTarget> columns;
  bool has_time = false;
  for (const std::string_view cell : split(*header)) {
    const std::string name(cell);
    if (name == "t") {
      if (has_time) throw InvalidInput(line_field(header_line), "column 't' appears twice");
      has_time = true;
      columns.push_back({.time = true});
      continue;
    }
    std::string axis_name = name;
    bool command = false;
    if (name.ends_with(".output")) {
      axis_name = name.substr(0, name.size() - 7);
    } else if (name.ends_with(".command")) {
      axis_name = name.substr(0, name.size() - 8);
      command = true;
    }
    if (axis_name.empty() || axis_name.size() > kMaxNameLength) {
      throw InvalidInput(line_field(header_line), "bad column name '" + name + "'");
    }
    std::size_t axis = 0;
    while (axis < input.axes.size() && input.axes[axis].name != axis_name) ++axis;
    if (axis == input.axes.size()) {
      if (input.axes.size() == kMaxAxes) {
        throw InvalidInput(line_field(header_line),
                           "more than " + std::to_string(kMaxAxes) + " axes");
      }
      input.axes.push_back({.name = axis_name});
      if (quantity) input.axes.back().quantity = *quantity;
    }
    for (const ColumnTarget& earlier : columns) {
      if (!earlier.time && earlier.axis == axis && earlier.command == command) {
        throw InvalidInput(line_field(header_line), "column '" + name + "' appears twice");
      }
    }
    columns.push_back({.axis = axis, .command = command});
  }
  if (input.axes.empty()) {
    throw InvalidInput(line_field(header_line), "no axis column (expected e.g. t,x,y)");
  }

  // Rows, into column-major buffers.
  std::vector<std::vector<double>> values(columns.size());
  while (const auto line = next_line()) {
    const auto cells = split(*line);
    if (cells.size() != columns.size()) {
      throw InvalidInput(line_field(line_number), "has " + std::to_string(cells.size()) +
                                                      " cells, the header " +
                                                      std::to_string(columns.size()));
    }
    if (values[0].size() == kMaxSamplesPerAxis) {
      throw InvalidInput(line_field(line_number),
                         "more than " + std::to_string(kMaxSamplesPerAxis) + " samples");
    }
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const auto value = to_number(cells[c]);
      if (!value) {
        throw InvalidInput(
            line_field(line_number),
            "cell " + std::to_string(c + 1) + " is not a number: '" + std::string(cells[c]) + "'");
      }
      values[c].push_back(*value);
    }
  }
  const std::size_t samples = values[0].size();
  if (samples == 0) throw InvalidInput("", "the CSV body has a header but no samples");

  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (columns[c].time) continue;
    MeasuredAxis& axis = input.axes[columns[c].axis];
    const Eigen::VectorXd column = Eigen::Map<const Eigen::VectorXd>(
        values[c].data(), static_cast<Eigen::Index>(values[c].size()));
    if (columns[c].command) {
      axis.command = column;
    } else {
      axis.output = column;
    }
  }
  for (std::size_t a = 0; a < input.axes.size(); ++a) {
    const std::string field = indexed("axes", a);
    if (input.axes[a].output.size() == 0) {
      throw InvalidInput(field + ".output", "axis '" + input.axes[a].name +
                                                "' has a command column but no output column");
    }
    check_finite(input.axes[a].output, field + ".output");
    if (input.axes[a].command) check_finite(*input.axes[a].command, field + ".command");
  }

  // Sample time: from a uniform t column (end points: robust to rounded printing), or given.
  std::optional<double> from_time;
  for (std::size_t c = 0; c < columns.size() && has_time; ++c) {
    if (!columns[c].time) continue;
    const std::vector<double>& t = values[c];
    if (samples < 2) throw InvalidInput("t", "needs two samples or more to give the sample time");
    const double dt = (t.back() - t.front()) / static_cast<double>(samples - 1);
    if (!std::isfinite(dt) || !(dt > 0)) {
      throw InvalidInput("t", "must increase (seconds, uniformly sampled)");
    }
    for (std::size_t k = 0; k < samples; ++k) {
      const double expected = t.front() + static_cast<double>(k) * dt;
      if (!(std::abs(t[k] - expected) <= 0.01 * dt)) {
        throw InvalidInput("t[" + std::to_string(k) + "]",
                           "not uniformly sampled: " + std::to_string(t[k]) + " s, expected " +
                               std::to_string(expected) + " s (sample time " + std::to_string(dt) +
                               " s)");
      }
    }
    from_time = dt;
  }
  if (query_value(query, "sample_time_s")) {
    const double given = query_number(query, "sample_time_s");
    if (!(given > 0)) throw InvalidInput("sample_time_s", "must be > 0");
    if (from_time && std::abs(*from_time - given) > 1e-9 * given) {
      throw InvalidInput("sample_time_s", "the query says " + std::to_string(given) +
                                              " s, the t column " + std::to_string(*from_time) +
                                              " s");
    }
    input.sample_time_s = given;
  } else if (from_time) {
    input.sample_time_s = *from_time;
  } else {
    throw InvalidInput("sample_time_s", "missing: give a t column or ?sample_time_s=");
  }
  return input;
}

}  // namespace quell::codec
