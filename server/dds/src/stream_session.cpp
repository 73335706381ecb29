#include "stream_session.hpp"

#include <cmath>
#include <type_traits>

#include "quell/codec/limits.hpp"
#include "quell/codec/stream_codec.hpp"
#include "quell/dds/convert.hpp"
#include "quell/error.hpp"

namespace quell::dds {

namespace {

std::string indexed(const std::string& name, std::size_t index) {
  return name + "[" + std::to_string(index) + "]";
}

quell::PlantModel resolve_plant(const StreamAxis& axis, const std::string& field,
                                const codec::PlantResolver& plants) {
  if (!axis.plant_id().empty() && !axis.plant().empty()) {
    throw InvalidInput(field + ".plant", "give either plant_id or an inline plant, not both");
  }
  if (!axis.plant_id().empty()) {
    auto found = plants(axis.plant_id());
    if (!found)
      throw InvalidInput(field + ".plant_id", "unknown plant id '" + axis.plant_id() + "'");
    return *found;
  }
  if (axis.plant().empty()) throw InvalidInput(field + ".plant_id", "each axis needs a plant");
  const std::string plant_field = field + ".plant[0]";
  try {
    return codec::plant_from_json(plant_to_c1(axis.plant().front(), plant_field)).model;
  } catch (const InvalidInput& error) {
    if (error.field().starts_with(plant_field)) throw;
    throw error.at(plant_field);
  }
}

// The typed StreamLookahead over what options_json (or the defaults) gave; each value may
// come from one place only.
void apply_typed_lookahead(const StreamLookahead& typed, const nlohmann::json& options,
                           StreamSettings& settings) {
  const auto in_options = [&](const char* section, const char* key) {
    return options.is_object() && options.contains(section) && options[section].is_object() &&
           options[section].contains(key);
  };
  const auto take = [&](std::int32_t value, const char* name, const char* section, const char* key,
                        long max, auto& target) {
    if (value == 0) return;
    const std::string field = std::string("lookahead.") + name;
    if (in_options(section, key)) {
      throw InvalidInput(field,
                         std::string("is also given in options_json.") + section + "." + key);
    }
    if (value < 0 || value > max) {
      throw InvalidInput(field,
                         "must be in [1, " + std::to_string(max) + "], or 0 for the default");
    }
    target = static_cast<std::remove_reference_t<decltype(target)>>(value);
  };
  take(typed.degree(), "degree", "spline", "degree", static_cast<long>(codec::kMaxSplineDegree),
       settings.degree);
  take(typed.knot_spacing_samples(), "knot_spacing_samples", "spline", "knot_spacing_samples",
       static_cast<long>(codec::kMaxSamplesPerAxis), settings.knot_spacing_samples);
  take(typed.window_samples(), "window_samples", "lookahead", "window_samples",
       static_cast<long>(codec::kMaxSamplesPerAxis), settings.window_samples);
  take(typed.commit_samples(), "commit_samples", "lookahead", "commit_samples",
       static_cast<long>(codec::kMaxSamplesPerAxis), settings.commit_samples);
}

}  // namespace

CommandSegment StreamSession::answer(std::uint64_t sequence, std::string status) const {
  CommandSegment reply;
  reply.stream_id(stream_id_);
  reply.sequence_number(sequence);
  reply.first_sample(emitted_);
  reply.delay_samples(axes_.empty() ? 0 : static_cast<std::int32_t>(axes_.front().delay_samples()));
  reply.status(std::move(status));
  if (learning_) reply.model_revision(learning_->revision_of(emitted_ > 0 ? emitted_ - 1 : 0));
  return reply;
}

void StreamSession::open(const TrajectorySegment& first, const codec::PlantResolver& plants) {
  if (!(first.sample_time_s() > 0) || !std::isfinite(first.sample_time_s())) {
    throw InvalidInput("sample_time_s", "must be a finite number > 0");
  }
  if (first.axes().empty()) throw InvalidInput("axes", "segment 0 must declare the axes");
  if (first.axes().size() > codec::kMaxAxes) {
    throw InvalidInput("axes", "at most " + std::to_string(codec::kMaxAxes) + " axes");
  }
  nlohmann::json options;
  if (!first.options_json().empty()) {
    try {
      options = codec::parse_json(first.options_json());
    } catch (const InvalidInput& error) {
      throw error.at("options_json");
    }
  }
  StreamSettings settings =
      codec::stream_settings_from_json(options, first.sample_time_s(), "options_json");
  apply_typed_lookahead(first.lookahead(), options, settings);
  const codec::StreamLearning learning = codec::stream_learning_from_json(options, "options_json");
  if (!learning.online) settings.history_s = 0;  // no command history, no per-segment work
  std::vector<quell::PlantModel> models;
  for (std::size_t a = 0; a < first.axes().size(); ++a) {
    models.push_back(resolve_plant(first.axes()[a], indexed("axes", a), plants));
  }
  std::vector<StreamingCompensator> axes;
  for (std::size_t a = 0; a < models.size(); ++a) {
    try {
      axes.emplace_back(models[a], settings);
    } catch (const InvalidInput& error) {
      // Core names StreamSettings members (the typed lookahead's) or the plant's fields.
      const std::string& field = error.field();
      const bool default_commit =
          first.lookahead().commit_samples() == 0 && !options.contains("lookahead");
      if (field == "commit_samples" && default_commit) {
        // B > W, and the client left B at 0: say where B came from.
        throw InvalidInput("lookahead.commit_samples",
                           "is 0, and its default " + std::to_string(settings.commit_samples) +
                               " is more than window_samples " +
                               std::to_string(settings.window_samples) +
                               ": give commit_samples from 1 to window_samples");
      }
      if (field == "window_samples" || field == "commit_samples" ||
          field == "knot_spacing_samples" || field == "degree") {
        throw InvalidInput("lookahead." + field, error.problem());
      }
      if (field == "sample_time_s") throw;
      throw error.at(indexed("axes", a) + ".plant");
    }
  }
  std::unique_ptr<StreamLearning> learner;
  if (learning.online)
    learner = std::make_unique<StreamLearning>(models, learning, first.sample_time_s());
  sample_time_s_ = first.sample_time_s();
  axes_ = std::move(axes);
  learning_ = std::move(learner);
}

void StreamSession::check_samples(const TrajectorySegment& segment) const {
  if (segment.sequence_number() > 0 && !segment.axes().empty()) {
    throw InvalidInput("axes", "only segment 0 declares the axes");
  }
  if (segment.sequence_number() > 0 && !segment.options_json().empty()) {
    throw InvalidInput("options_json", "only segment 0 carries the settings");
  }
  if (segment.sample_time_s() != sample_time_s_) {
    throw InvalidInput("sample_time_s",
                       "must stay " + std::to_string(sample_time_s_) + " s for the whole stream");
  }
  if (segment.samples().size() != axes_.size()) {
    throw InvalidInput("samples", "has " + std::to_string(segment.samples().size()) +
                                      " axes; the stream has " + std::to_string(axes_.size()));
  }
  const std::size_t length = segment.samples().front().size();
  for (std::size_t a = 0; a < segment.samples().size(); ++a) {
    const std::vector<double>& values = segment.samples()[a];
    if (values.size() != length) {
      throw InvalidInput(indexed("samples", a),
                         "has " + std::to_string(values.size()) + " samples; samples[0] has " +
                             std::to_string(length) + " (all axes must be the same length)");
    }
    for (std::size_t k = 0; k < values.size(); ++k) {
      if (!std::isfinite(values[k])) {
        throw InvalidInput(indexed(indexed("samples", a), k), "must be a finite number");
      }
    }
  }
}

CommandSegment StreamSession::process(const TrajectorySegment& segment,
                                      const codec::PlantResolver& plants) {
  if (ended_) return answer(segment.sequence_number(), "unknown_stream");
  if (segment.sequence_number() != expected_sequence_) {
    CommandSegment reply = answer(segment.sequence_number(), "out_of_order");
    reply.error_field("sequence_number");
    reply.message("expected " + std::to_string(expected_sequence_) + ", got " +
                  std::to_string(segment.sequence_number()));
    return reply;
  }
  try {
    if (segment.sequence_number() == 0) open(segment, plants);
    check_samples(segment);
  } catch (const InvalidInput& error) {
    if (segment.sequence_number() == 0) {  // segment 0 may be sent again
      axes_.clear();
      learning_.reset();
    }
    CommandSegment reply = answer(segment.sequence_number(), "invalid");
    reply.error_field(error.field());
    reply.message(error.problem());
    return reply;
  }
  ++expected_sequence_;
  build_ahead_ = segment.sequence_number() > 0;

  // Models refined since the last segment take over from the next window on.
  if (learning_) learning_->apply(axes_);
  std::vector<std::vector<double>> commands(axes_.size());
  for (std::size_t a = 0; a < axes_.size(); ++a) {
    const std::vector<double>& desired = segment.samples()[a];
    SolverStatus status = axes_[a].push(desired, commands[a]);
    if (status == SolverStatus::kOptimal && segment.end()) status = axes_[a].finish(commands[a]);
    if (status != SolverStatus::kOptimal) {
      ended_ = true;
      CommandSegment reply = answer(segment.sequence_number(),
                                    status == SolverStatus::kInfeasible ? "infeasible" : "failed");
      reply.error_field(indexed("axes", a));
      reply.message(axes_[a].message());
      return reply;
    }
  }
  CommandSegment reply = answer(segment.sequence_number(), segment.end() ? "finished" : "ok");
  emitted_ += commands.front().size();
  if (learning_) {
    learning_->on_commands(commands);
    reply.model_revision(learning_->revision_of(emitted_ > 0 ? emitted_ - 1 : 0));
  }
  reply.commands(std::move(commands));
  if (segment.end()) ended_ = true;
  return reply;
}

bool StreamSession::work_ahead() {
  if (ended_) return false;
  // A refined model (its state rebuilt over 3 s of command, ~1-2 ms) in the gap after a reply.
  if (learning_ && learning_->apply(axes_)) return true;
  // First the windows whose samples have arrived: the next segment needs them.
  for (StreamingCompensator& axis : axes_) {
    if (axis.work_ahead(false)) return true;
  }
  // Then one window built ahead per gap between segments (the first ones of the stream, ~1 ms
  // each), none before segment 1, which a controller sends as soon as segment 0 is answered:
  // so that a segment arriving waits for at most one such build, and streams that open
  // together spread theirs over their first segments.
  if (!build_ahead_) return false;
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const std::size_t a = (next_axis_ + i) % axes_.size();
    if (axes_[a].work_ahead(true)) {
      next_axis_ = (a + 1) % axes_.size();
      build_ahead_ = false;
      return false;
    }
  }
  return false;
}

bool StreamSession::wants_work_ahead() {
  if (ended_) return false;
  if (learning_ && learning_->has_results()) return true;
  for (StreamingCompensator& axis : axes_)
    if (axis.has_work_ahead(build_ahead_)) return true;
  return false;
}

std::optional<MeasurementStatus> StreamSession::measure(const MeasurementSegment& segment,
                                                        const StreamLearning::FitRunner& run) {
  MeasurementStatus status;
  status.stream_id(stream_id_);
  status.first_sample(segment.first_sample());
  if (ended_ || axes_.empty()) {
    status.status("unknown_stream");
    status.error_field("stream_id");
    status.message(ended_ ? "the stream has ended" : "the stream has not been opened");
    return status;
  }
  if (!learning_) {
    status.status("not_learning");
    status.error_field("stream_id");
    status.message(
        "the stream did not opt into online learning (segment 0 options_json "
        "{\"learning\": {\"online\": true}})");
    return status;
  }
  try {
    learning_->on_measurement(segment, run);
  } catch (const InvalidInput& error) {
    status.status("invalid");
    status.error_field(error.field());
    status.message(error.problem());
    return status;
  }
  return std::nullopt;
}

CommandSegment StreamSession::close(const std::string& why) {
  ended_ = true;
  // Like every answer of an open stream: the delay W, the next segment's sequence number.
  CommandSegment reply = answer(expected_sequence_, "closed");
  reply.message(why);
  return reply;
}

}  // namespace quell::dds
