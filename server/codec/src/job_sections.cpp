#include "job_sections.hpp"

#include <string>

#include "quell/codec/enums.hpp"
#include "quell/codec/limits.hpp"

namespace quell::codec::detail {
namespace {

constexpr std::array<const char*, 3> kDerivativeNames{"velocity", "acceleration", "jerk"};

TravelRange read_travel_range(const JsonNode& node) {
  node.expect_object({"min", "max"});
  TravelRange range;
  if (const auto min = node.optional("min")) range.min = min->number();
  if (const auto max = node.optional("max")) range.max = max->number();
  return range;
}

/// {"min": .., "max": ..} for every axis, or an array of them, one per axis (core checks the
/// count against the axes and min < max).
std::vector<TravelRange> read_travel(const JsonNode& node) {
  if (!node.value().is_array()) return {read_travel_range(node)};
  const std::size_t count = node.expect_array(kMaxAxes);
  std::vector<TravelRange> ranges;
  for (std::size_t i = 0; i < count; ++i) ranges.push_back(read_travel_range(node.element(i)));
  return ranges;
}

DerivativeLimits read_derivative_limits(const JsonNode& node) {
  node.expect_object({"velocity", "acceleration", "jerk", "position"});
  DerivativeLimits limits;
  for (std::size_t r = 0; r < kDerivativeNames.size(); ++r) {
    if (const auto value = node.optional(kDerivativeNames[r])) {
      limits.by_order[r] = value->positive_number();
    }
  }
  if (const auto position = node.optional("position")) limits.position = read_travel(*position);
  return limits;
}

}  // namespace

namespace {

/// "control_points": "auto" / "knots": "adaptive" and their options (claim 8).
void read_spline_search(const JsonNode& spline, SplineSpec& spec) {
  const auto is = [&](const char* key, const char* word) {
    const auto node = spline.optional(key);
    return node && node->value().is_string() && node->value() == word;
  };
  const bool auto_count = is("control_points", "auto"), adaptive = is("knots", "adaptive");
  for (const char* key : {"control_points", "knots"}) {
    const auto node = spline.optional(key);
    if (node && node->value().is_string() && !auto_count && !adaptive)
      node->fail(std::string("the only word allowed is ") +
                 (std::string(key) == "knots" ? "\"adaptive\"" : "\"auto\""));
  }
  if (auto_count && adaptive)
    spline.fail("give control_points \"auto\" or knots \"adaptive\", not both");
  if (!auto_count && !adaptive) {
    for (const char* key : {"target_rms", "min_control_points", "max_control_points"})
      if (const auto node = spline.optional(key))
        node->fail("only with control_points \"auto\" or knots \"adaptive\"");
    return;
  }
  SplineSearchSpec search;
  search.mode =
      auto_count ? SplineSearchSpec::Mode::kControlPoints : SplineSearchSpec::Mode::kAdaptiveKnots;
  if (const auto target = spline.optional("target_rms"))
    search.target_rms = target->positive_number();
  if (const auto lo = spline.optional("min_control_points"))
    search.min_control_points = static_cast<int>(lo->integer(2, kMaxControlPoints));
  if (const auto hi = spline.optional("max_control_points"))
    search.max_control_points = static_cast<int>(hi->integer(2, kMaxControlPoints));
  spec.search = search;
}

}  // namespace

SplineSpec read_spline(const JsonNode& spline) {
  spline.expect_object({"degree", "control_points", "knot_spacing_samples", "knots", "weights",
                        "target_rms", "min_control_points", "max_control_points"});
  SplineSpec spec;
  if (const auto degree = spline.optional("degree")) {
    spec.degree = static_cast<int>(degree->integer(1, kMaxSplineDegree));
  }
  read_spline_search(spline, spec);
  const bool adaptive = spec.search && spec.search->mode == SplineSearchSpec::Mode::kAdaptiveKnots;
  // Adaptive knots start from a uniform spline: control_points may give its count.
  const int choices = int{spline.has("control_points")} + int{spline.has("knot_spacing_samples")} +
                      int{spline.has("knots") && !adaptive};
  if (choices > 1) {
    spline.fail("give at most one of control_points, knot_spacing_samples and knots");
  }
  if (adaptive && spline.has("knot_spacing_samples")) {
    spline.fail("knots \"adaptive\" starts from uniform knots: give control_points or nothing");
  }
  const bool auto_count = spec.search && !adaptive;
  if (const auto count = spline.optional("control_points"); count && !auto_count) {
    spec.control_points = static_cast<int>(count->integer(2, kMaxControlPoints));
  }
  if (const auto spacing = spline.optional("knot_spacing_samples")) {
    spec.knot_spacing_samples = spacing->positive_number();
  }
  if (const auto knots = spline.optional("knots"); knots && !adaptive) {
    const std::size_t size = knots->expect_array(kMaxKnots);
    spec.knots.reserve(size);
    for (std::size_t i = 0; i < size; ++i) spec.knots.push_back(knots->number_at(i));
  }
  if (const auto weights = spline.optional("weights")) {
    const std::size_t size = weights->expect_array(kMaxControlPoints);
    spec.weights.reserve(size);
    for (std::size_t i = 0; i < size; ++i) {
      spec.weights.push_back(weights->element(i).positive_number());
    }
  }
  return spec;
}

Limits read_limits(const JsonNode& limits) {
  limits.expect_object({"command", "output"});
  Limits result;
  if (const auto command = limits.optional("command")) {
    result.command = read_derivative_limits(*command);
  }
  if (const auto output = limits.optional("output")) {
    result.output = read_derivative_limits(*output);
  }
  return result;
}

Objective read_objective(const JsonNode& objective) {
  objective.expect_object({"norm", "max_error_weight"});
  Objective result;
  if (const auto norm = objective.optional("norm")) {
    const nlohmann::json& v = norm->value();
    if (v.is_string() && v.get<std::string>() == "inf") {
      result.norm = ErrorNorm::kInf;
    } else if ((v.is_number() && v.get<double>() == 2) ||
               (v.is_string() && v.get<std::string>() == "2")) {
      result.norm = ErrorNorm::kTwo;
    } else {
      norm->fail("unknown norm " + v.dump() + " (allowed: 2, \"inf\")");
    }
  }
  if (const auto weight = objective.optional("max_error_weight")) {
    result.max_error_weight = weight->non_negative_number();
  }
  return result;
}

int read_initial_conditions(const JsonNode& initial_conditions) {
  initial_conditions.expect_object({"derivatives"});
  const auto derivatives = initial_conditions.optional("derivatives");
  // Up to degree - 1 derivatives of the spline are continuous; core checks against the degree.
  return derivatives ? static_cast<int>(derivatives->integer(-1, kMaxSplineDegree - 1))
                     : CompensationJob{}.initial_derivatives;
}

std::array<double, 3> read_tracking_weights(const JsonNode& weights) {
  weights.expect_object({"velocity", "acceleration", "jerk"});
  std::array<double, 3> result = CompensationJob{}.tracking_weights;
  for (std::size_t r = 0; r < kDerivativeNames.size(); ++r) {
    if (const auto value = weights.optional(kDerivativeNames[r])) {
      result[r] = value->non_negative_number();
    }
  }
  return result;
}

Lookahead read_lookahead(const JsonNode& lookahead) {
  lookahead.expect_object({"mode", "window_samples", "commit_samples"});
  const JsonNode mode_node = lookahead.required("mode");
  const std::string name = mode_node.string(kMaxNameLength);
  const auto mode = enum_from_string<LookaheadMode>(name);
  if (!mode) {
    mode_node.fail("unknown lookahead mode '" + name +
                   "' (allowed: " + enum_names<LookaheadMode>() + ")");
  }
  Lookahead result;
  result.mode = *mode;
  if (*mode == LookaheadMode::kFull) {
    for (const char* key : {"window_samples", "commit_samples"}) {
      if (const auto extra = lookahead.optional(key)) extra->fail("only used with mode 'limited'");
    }
    return result;
  }
  result.window_samples =
      static_cast<int>(lookahead.required("window_samples").integer(1, kMaxSamplesPerAxis));
  // B <= W: each window commits at most what it has seen.
  result.commit_samples =
      static_cast<int>(lookahead.required("commit_samples").integer(1, result.window_samples));
  return result;
}

}  // namespace quell::codec::detail
