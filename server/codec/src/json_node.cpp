#include "json_node.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "quell/error.hpp"

namespace quell::codec::detail {
namespace {

// Levenshtein distance, for "did you mean" on unknown keys (keys are short).
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string article_for(std::string_view noun) {
  return std::string(noun.find_first_of("aeiou") == 0 ? "an " : "a ") + std::string(noun);
}

std::string expected(std::string_view what, const nlohmann::json& got) {
  return "expected " + article_for(what) + ", got " + std::string(json_type_name(got));
}

std::string format_number(double value) {
  return nlohmann::json(value).dump();
}

}  // namespace

std::string join_path(const std::string& parent, std::string_view key) {
  return parent.empty() ? std::string(key) : parent + "." + std::string(key);
}

std::string join_index(const std::string& parent, std::size_t index) {
  return parent + "[" + std::to_string(index) + "]";
}

std::string_view json_type_name(const nlohmann::json& value) {
  return value.type_name();
}

void JsonNode::fail(const std::string& problem) const {
  throw InvalidInput(path_, problem);
}

void JsonNode::expect_object() const {
  if (!value_->is_object()) fail(expected("object", *value_));
}

void JsonNode::expect_object(std::initializer_list<std::string_view> allowed) const {
  expect_object();
  for (const auto& [key, member] : value_->items()) {
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string problem = "unknown field";
    std::string_view closest;
    std::size_t best = 3;  // suggest only for one or two typos
    std::string names;
    for (const std::string_view name : allowed) {
      if (!names.empty()) names += ", ";
      names += name;
      const std::size_t distance = edit_distance(key, name);
      if (distance < best) {
        best = distance;
        closest = name;
      }
    }
    if (!closest.empty()) problem += " (did you mean '" + std::string(closest) + "'?)";
    problem += "; allowed fields: " + names;
    throw InvalidInput(join_path(path_, key), problem);
  }
}

bool JsonNode::has(std::string_view key) const {
  const auto it = value_->find(key);
  return it != value_->end() && !it->is_null();
}

JsonNode JsonNode::required(std::string_view key) const {
  const auto it = value_->find(key);
  if (it == value_->end()) throw InvalidInput(join_path(path_, key), "missing required field");
  if (it->is_null()) throw InvalidInput(join_path(path_, key), "required field is null");
  return JsonNode(*it, join_path(path_, key));
}

std::optional<JsonNode> JsonNode::optional(std::string_view key) const {
  const auto it = value_->find(key);
  if (it == value_->end() || it->is_null()) return std::nullopt;
  return JsonNode(*it, join_path(path_, key));
}

std::size_t JsonNode::expect_array(std::size_t max_size, bool allow_empty) const {
  if (!value_->is_array()) fail(expected("array", *value_));
  const std::size_t size = value_->size();
  if (size == 0 && !allow_empty) fail("must not be empty");
  if (size > max_size) {
    fail("has " + std::to_string(size) + " entries, more than the maximum " +
         std::to_string(max_size));
  }
  return size;
}

JsonNode JsonNode::element(std::size_t index) const {
  return JsonNode((*value_)[index], join_index(path_, index));
}

double JsonNode::number_at(std::size_t index) const {
  const nlohmann::json& element = (*value_)[index];
  if (element.is_number()) {
    const double value = element.get<double>();
    if (std::isfinite(value)) return value;
  }
  return this->element(index).number();  // throws with the element's path
}

double JsonNode::number() const {
  if (!value_->is_number()) fail(expected("number", *value_));
  const double value = value_->get<double>();
  // parse_json refuses NaN and overflow already; documents built in code may still hold them.
  if (!std::isfinite(value)) fail("must be a finite number");
  return value;
}

double JsonNode::positive_number() const {
  const double value = number();
  if (!(value > 0)) fail("must be > 0, got " + format_number(value));
  return value;
}

double JsonNode::non_negative_number() const {
  const double value = number();
  if (value < 0) fail("must be >= 0, got " + format_number(value));
  return value;
}

std::int64_t JsonNode::integer(std::int64_t min, std::int64_t max) const {
  if (!value_->is_number()) fail(expected("integer", *value_));
  const auto range_error = [&](const std::string& got) {
    fail("must be an integer from " + std::to_string(min) + " to " + std::to_string(max) +
         ", got " + got);
  };
  if (value_->is_number_unsigned()) {
    const auto value = value_->get<std::uint64_t>();
    if (value > static_cast<std::uint64_t>(max)) range_error(std::to_string(value));
    return static_cast<std::int64_t>(value);
  }
  std::int64_t value = 0;
  if (value_->is_number_integer()) {
    value = value_->get<std::int64_t>();
  } else {
    const double real = value_->get<double>();
    if (!std::isfinite(real)) fail("must be a finite number");
    if (std::trunc(real) != real) fail("expected an integer, got " + format_number(real));
    // Outside this range the cast below would be undefined; any such value is out of range.
    if (std::abs(real) > 9.0e15) range_error(format_number(real));
    value = static_cast<std::int64_t>(real);
  }
  if (value < min || value > max) range_error(std::to_string(value));
  return value;
}

std::string JsonNode::string(std::size_t max_length, bool allow_empty) const {
  if (!value_->is_string()) fail(expected("string", *value_));
  const auto& text = value_->get_ref<const std::string&>();
  if (text.empty() && !allow_empty) fail("must not be empty");
  if (text.size() > max_length) {
    fail("is " + std::to_string(text.size()) + " characters long, more than the maximum " +
         std::to_string(max_length));
  }
  return text;
}

}  // namespace quell::codec::detail
