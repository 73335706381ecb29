#include <charconv>
#include <cmath>

#include "quell/codec/json_codec.hpp"
#include "quell/error.hpp"
#include "quell/toolpath.hpp"
#include "routes.hpp"

namespace quell::service::routes {

std::optional<std::size_t> plot_max_points(const Context& context, const Target& target,
                                           HttpResponse& error) {
  try {
    return query_size(target, "max_points", context.config.limits.default_plot_points, 2,
                      context.config.limits.max_plot_points);
  } catch (const InvalidInput& invalid_query) {
    error = invalid("invalid_query", invalid_query);
    return std::nullopt;
  }
}

std::size_t query_size(const Target& target, const std::string& key, std::size_t fallback,
                       std::size_t min, std::size_t max) {
  const auto found = target.query.find(key);
  if (found == target.query.end()) return fallback;
  const std::string& text = found->second;
  std::size_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc{} || end != text.data() + text.size()) {
    throw InvalidInput(key, "expected a whole number, got '" + text + "'");
  }
  if (value < min || value > max) {
    throw InvalidInput(
        key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + text);
  }
  return value;
}

double query_number(const Target& target, const std::string& key, double fallback) {
  const auto found = target.query.find(key);
  if (found == target.query.end()) return fallback;
  const std::string& text = found->second;
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc{} || end != text.data() + text.size() || !std::isfinite(value)) {
    throw InvalidInput(key, "expected a finite number, got '" + text + "'");
  }
  return value;
}

std::optional<nlohmann::json> parse_body(const HttpRequest& request, HttpResponse& error) {
  try {
    return codec::parse_json(request.body);
  } catch (const InvalidInput& parse_error) {
    error = error_response(400, "invalid_json", parse_error.field(), parse_error.problem());
    return std::nullopt;
  }
}

HttpResponse not_found(const std::string& what, const std::string& id) {
  return error_response(404, "not_found", "", "no " + what + " with id '" + id + "'");
}

HttpResponse invalid(const std::string& code, const std::exception& error) {
  if (const auto* gcode = dynamic_cast<const GcodeError*>(&error)) {
    // G-code errors also say where in the program: line (1-based) and word.
    HttpResponse response = json_response(400, {{"error",
                                                 {{"code", code},
                                                  {"field", gcode->field()},
                                                  {"message", gcode->problem()},
                                                  {"line", gcode->line()},
                                                  {"word", gcode->word()}}}});
    response.error_code = code;
    return response;
  }
  if (const auto* input = dynamic_cast<const InvalidInput*>(&error)) {
    return error_response(400, code, input->field(), input->problem());
  }
  return error_response(400, code, "", error.what());
}

}  // namespace quell::service::routes
