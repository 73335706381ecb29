#include "quell/codec/stream_codec.hpp"

#include <cmath>

#include "job_sections.hpp"
#include "json_node.hpp"
#include "quell/codec/limits.hpp"
#include "quell/error.hpp"

namespace quell::codec {

using detail::JsonNode;

StreamSettings stream_settings_from_json(const nlohmann::json& options, double sample_time_s,
                                         const std::string& root) {
  StreamSettings settings;
  settings.sample_time_s = sample_time_s;
  if (options.is_null()) return settings;
  const JsonNode node(options, root);
  node.expect_object({"spline", "lookahead", "limits", "initial_conditions", "learning"});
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
    // W and B come from one place: this object (both), or the typed lookahead and the
    // defaults; so B <= W is checked against the W it goes with.
    const nlohmann::json& object = lookahead->value();
    if (object.is_object() && object.value("mode", nlohmann::json()) == "limited") {
      for (const char* key : {"window_samples", "commit_samples"}) {
        if (object.contains(key)) continue;
        throw InvalidInput(detail::join_path(lookahead->path(), key),
                           "missing: a lookahead in options_json gives both window_samples and "
                           "commit_samples (or leave it out and use the typed lookahead)");
      }
    }
    const Lookahead read = detail::read_lookahead(*lookahead);
    if (read.mode != LookaheadMode::kLimited) {
      lookahead->required("mode").fail("a stream needs mode 'limited'");
    }
    settings.window_samples = read.window_samples;
    settings.commit_samples = read.commit_samples;
  }
  if (const auto limits = node.optional("limits")) {
    settings.limits = detail::read_limits(*limits);
    // A stream is limited look-ahead: its windows have no travel rows.
    for (const char* side : {"command", "output"})
      if (const auto s = limits->optional(side))
        if (const auto position = s->optional("position"))
          position->fail("travel limits need full look-ahead; a stream cannot take them");
  }
  if (const auto initial = node.optional("initial_conditions")) {
    settings.initial_derivatives = detail::read_initial_conditions(*initial);
  }
  return settings;
}

StreamLearning stream_learning_from_json(const nlohmann::json& options, const std::string& root) {
  StreamLearning learning;
  if (!options.is_object()) return learning;
  const auto section = JsonNode(options, root).optional("learning");
  if (!section) return learning;
  section->expect_object({"online", "refit_samples", "delay_samples"});
  if (const auto online = section->optional("online")) {
    if (!online->value().is_boolean()) online->fail("must be true or false");
    learning.online = online->value().get<bool>();
  }
  if (const auto refit = section->optional("refit_samples")) {
    learning.refit_samples =
        static_cast<long>(refit->integer(100, static_cast<std::int64_t>(kMaxSamplesPerAxis)));
  }
  if (const auto delay = section->optional("delay_samples")) {
    learning.delay_samples = static_cast<long>(delay->integer(0, 10'000));
  }
  return learning;
}

}  // namespace quell::codec
