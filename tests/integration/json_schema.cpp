#include "json_schema.hpp"

#include <set>

namespace quell::testing {
namespace {

using nlohmann::json;

const std::set<std::string> kAnnotations{"$schema", "$id",    "title",    "description", "$defs",
                                         "default", "format", "examples", "$comment"};

class Validator {
 public:
  Validator(const json& root, const SchemaFiles& files) : root_(root), files_(files) {}

  void check(const json& schema, const json& value, const std::string& path) {
    if (schema.is_boolean()) {
      if (!schema.get<bool>()) fail(path, "no value allowed here");
      return;
    }
    for (const auto& [keyword, argument] : schema.items()) {
      if (kAnnotations.count(keyword) != 0) continue;
      if (keyword == "$ref") {
        const std::string ref = argument.get<std::string>();
        const std::size_t hash = ref.find('#');
        // "other.schema.json#/$defs/x": a definition of another file, rooted in that file.
        const auto defined_in = hash == std::string::npos || hash == 0
                                    ? files_.end()
                                    : files_.find(ref.substr(0, hash));
        if (const auto file = files_.find(ref); file != files_.end()) {
          Validator other(file->second, files_);  // its own "#/$defs" apply inside it
          other.check(file->second, value, path);
          errors.insert(errors.end(), other.errors.begin(), other.errors.end());
        } else if (defined_in != files_.end()) {
          Validator other(defined_in->second, files_);
          other.check(other.resolve(ref.substr(hash)), value, path);
          errors.insert(errors.end(), other.errors.begin(), other.errors.end());
        } else {
          check(resolve(ref), value, path);
        }
      } else if (keyword == "type") {
        check_type(argument, value, path);
      } else if (keyword == "enum") {
        bool found = false;
        for (const json& allowed : argument) found |= allowed == value;
        if (!found) fail(path, "value " + value.dump() + " not in enum " + argument.dump());
      } else if (keyword == "const") {
        if (argument != value) fail(path, "expected " + argument.dump());
      } else if (keyword == "required") {
        if (!value.is_object()) continue;
        for (const json& name : argument) {
          if (!value.contains(name.get<std::string>())) {
            fail(path, "missing required property '" + name.get<std::string>() + "'");
          }
        }
      } else if (keyword == "properties") {
        if (!value.is_object()) continue;
        for (const auto& [name, subschema] : argument.items()) {
          if (value.contains(name)) check(subschema, value.at(name), path + "." + name);
        }
      } else if (keyword == "additionalProperties") {
        if (!value.is_object()) continue;
        const json properties = schema.value("properties", json::object());
        for (const auto& [name, member] : value.items()) {
          if (!properties.contains(name)) check(argument, member, path + "." + name);
        }
      } else if (keyword == "items") {
        if (!value.is_array()) continue;
        for (std::size_t i = 0; i < value.size(); ++i) {
          check(argument, value[i], path + "[" + std::to_string(i) + "]");
        }
      } else if (keyword == "minItems" || keyword == "maxItems") {
        if (!value.is_array()) continue;
        const auto bound = argument.get<std::size_t>();
        if (keyword == "minItems" ? value.size() < bound : value.size() > bound) {
          fail(path,
               keyword + " " + std::to_string(bound) + ", got " + std::to_string(value.size()));
        }
      } else if (keyword == "minimum" || keyword == "maximum" || keyword == "exclusiveMinimum") {
        if (!value.is_number()) continue;
        const double v = value.get<double>();
        const double bound = argument.get<double>();
        const bool ok = keyword == "minimum"   ? v >= bound
                        : keyword == "maximum" ? v <= bound
                                               : v > bound;
        if (!ok) fail(path, keyword + " " + argument.dump() + ", got " + value.dump());
      } else if (keyword == "oneOf" || keyword == "anyOf") {
        int matches = 0;
        for (const json& option : argument) matches += matches_schema(option, value) ? 1 : 0;
        if (keyword == "oneOf" ? matches != 1 : matches == 0) {
          fail(path, keyword + ": " + std::to_string(matches) + " alternatives match");
        }
      } else {
        fail(path, "schema uses unsupported keyword '" + keyword + "'");
      }
    }
  }

  std::vector<std::string> errors;

 private:
  bool matches_schema(const json& schema, const json& value) {
    Validator inner(root_, files_);
    inner.check(schema, value, "$");
    return inner.errors.empty();
  }

  const json& resolve(const std::string& ref) {
    const std::string prefix = "#/$defs/";
    if (ref.rfind(prefix, 0) != 0) throw std::runtime_error("unsupported $ref " + ref);
    return root_.at("$defs").at(ref.substr(prefix.size()));
  }

  void check_type(const json& argument, const json& value, const std::string& path) {
    auto is = [&](const std::string& type) {
      if (type == "object") return value.is_object();
      if (type == "array") return value.is_array();
      if (type == "string") return value.is_string();
      if (type == "number") return value.is_number();
      if (type == "integer") {
        return value.is_number_integer() ||
               (value.is_number_float() &&
                value.get<double>() ==
                    static_cast<double>(static_cast<long long>(value.get<double>())));
      }
      if (type == "boolean") return value.is_boolean();
      if (type == "null") return value.is_null();
      throw std::runtime_error("unknown type " + type);
    };
    bool ok = false;
    if (argument.is_string()) {
      ok = is(argument.get<std::string>());
    } else {
      for (const json& type : argument) ok |= is(type.get<std::string>());
    }
    if (!ok) fail(path, "expected type " + argument.dump() + ", got " + value.type_name());
  }

  void fail(const std::string& path, const std::string& message) {
    errors.push_back(path + ": " + message);
  }

  const json& root_;
  const SchemaFiles& files_;
};

}  // namespace

std::vector<std::string> validate_schema(const json& schema, const json& value,
                                         const SchemaFiles& files) {
  Validator validator(schema, files);
  validator.check(schema, value, "$");
  return validator.errors;
}

}  // namespace quell::testing
