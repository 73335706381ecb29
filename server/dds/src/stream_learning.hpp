// Online learning of one stream (opted in by segment 0's options_json "learning"): one core
// OnlineModelLearner per axis, fed the command segments sent and the MeasurementSegments
// received; fits run on a low-priority worker thread, never on the stream's thread, and a
// better model is applied to the axis' compensator at the next segment boundary.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "quell.h"
#include "quell/codec/stream_codec.hpp"
#include "quell/online_learning.hpp"
#include "quell/streaming.hpp"

namespace quell::dds {

class StreamLearning {
 public:
  /// Runs a fit somewhere else (the router's fit thread); the task may outlive the stream.
  using FitRunner = std::function<void(std::function<void()>)>;

  /// One learner per axis; throws InvalidInput ("axes[1].plant": not a modal model).
  StreamLearning(const std::vector<quell::PlantModel>& models, const codec::StreamLearning& options,
                 double sample_time_s);

  /// The commands just sent (one vector per axis), at `first_sample`.
  void on_commands(const std::vector<std::vector<double>>& commands);
  /// Checks the whole segment (throws InvalidInput naming the field, changing nothing), then
  /// feeds each axis' learner and starts the fits now due.
  void on_measurement(const MeasurementSegment& segment, const FitRunner& run);
  /// At a segment boundary: the finished fits' better models go to the compensators, as one
  /// new stream revision from the first sample they affect.
  /// Returns whether any fit was taken.
  bool apply(std::vector<StreamingCompensator>& axes);
  /// Whether finished fits wait for apply().
  bool has_results() const;
  /// The stream revision that produced command sample `sample`.
  std::uint32_t revision_of(std::uint64_t sample) const;
  std::uint32_t revision() const { return revision_; }

 private:
  // Finished fits, written by the fit thread, taken on the stream's thread.
  struct Mailbox {
    std::mutex mutex;
    std::vector<std::pair<std::size_t, std::optional<ModelRefinement>>> done;
  };

  std::vector<OnlineModelLearner> learners_;
  std::shared_ptr<Mailbox> mailbox_ = std::make_shared<Mailbox>();
  std::uint32_t revision_ = 0;
  std::deque<std::pair<std::uint64_t, std::uint32_t>> revisions_;  // (first sample, revision)
};

}  // namespace quell::dds
