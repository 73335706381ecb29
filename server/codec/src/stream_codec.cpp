#include "quell/codec/stream_codec.hpp"

#include <cmath>

#include "job_sections.hpp"
#include "json_node.hpp"
#include "quell/codec/limits.hpp"

namespace quell::codec {

using detail::JsonNode;

StreamSettings stream_settings_from_json(const nlohmann::json& options, double sample_time_s,
                                         const std::string& root) {
  StreamSettings settings;
  settings.sample_time_s = sample_time_s;
  if (options.is_null()) return settings;
  const JsonNode node(options, root);
  node.expect_object({"spline", "lookahead", "limits", "initial_conditions"});
  if (const auto spline = node.optional("spline")) {
    // A stream has no end to place knots against: only a uniform spacing makes sense.
    spline->expect_object({"degree", "knot_spacing_samples"});
    if (const auto degree = spline->optional("degree")) {
      settings.degree = static_cast<int>(degree->integer(1, kMaxSplineDegree));
    }
    if (const auto spacing = spline->optional("knot_spacing_samples")) {
      settings.knot_spacing_samples =
          static_cast<int>(spacing->integer(1, static_cast<std::int64_t>(kMaxSamplesPerAxis)));
    }
  }
  if (const auto lookahead = node.optional("lookahead")) {
    const Lookahead read = detail::read_lookahead(*lookahead);
    if (read.mode != LookaheadMode::kLimited) {
      lookahead->required("mode").fail("a stream needs mode 'limited'");
    }
    settings.window_samples = read.window_samples;
    settings.commit_samples = read.commit_samples;
  }
  if (const auto limits = node.optional("limits")) settings.limits = detail::read_limits(*limits);
  if (const auto initial = node.optional("initial_conditions")) {
    settings.initial_derivatives = detail::read_initial_conditions(*initial);
  }
  return settings;
}

}  // namespace quell::codec
