// A JSON value together with its path, so that every error names the full field.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace quell::codec::detail {

/// "a.b" / "a[3]" joined the way InvalidInput::at joins paths; `parent` may be empty.
std::string join_path(const std::string& parent, std::string_view key);
std::string join_index(const std::string& parent, std::size_t index);

/// A read-only view of one value of a JSON document and where it sits ("axes[0].desired").
/// The accessors check the JSON type and throw InvalidInput naming `path()` when it is wrong.
class JsonNode {
 public:
  JsonNode(const nlohmann::json& value, std::string path)
      : value_(&value), path_(std::move(path)) {}

  const nlohmann::json& value() const { return *value_; }
  const std::string& path() const { return path_; }
  bool is_null() const { return value_->is_null(); }

  /// Throws InvalidInput(path(), problem).
  [[noreturn]] void fail(const std::string& problem) const;

  /// Checks that this is an object whose keys are all in `allowed` (a typo such as "setle_s"
  /// is refused, with a suggestion when one allowed key is close).
  void expect_object(std::initializer_list<std::string_view> allowed) const;
  /// Checks only that this is an object.
  void expect_object() const;

  /// The member `key` of an object; throws "missing required field" when absent or null.
  JsonNode required(std::string_view key) const;
  /// The member `key`, or nullopt when absent or null (null means "not given").
  std::optional<JsonNode> optional(std::string_view key) const;
  bool has(std::string_view key) const;

  /// Array accessors: `expect_array` checks the type, the size limit and (unless allowed)
  /// emptiness, and returns the size.
  std::size_t expect_array(std::size_t max_size, bool allow_empty = false) const;
  JsonNode element(std::size_t index) const;
  /// element(index).number() without building the element's path unless it is refused (a
  /// trajectory has 10^4-10^6 of them).
  double number_at(std::size_t index) const;

  /// A finite number (JSON integer or float).
  double number() const;
  /// A number > 0 / >= 0.
  double positive_number() const;
  double non_negative_number() const;
  /// An integer in [min, max]; a float with an integral value (5.0) is accepted.
  std::int64_t integer(std::int64_t min, std::int64_t max) const;
  /// A string of at most `max_length` bytes, non-empty unless allowed.
  std::string string(std::size_t max_length, bool allow_empty = false) const;

 private:
  const nlohmann::json* value_;
  std::string path_;
};

/// "string", "number", "array", ... as used in "expected a number, got string".
std::string_view json_type_name(const nlohmann::json& value);

}  // namespace quell::codec::detail
