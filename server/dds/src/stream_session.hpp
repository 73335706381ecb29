// One stream of trajectory segments: checks each segment, feeds core's streaming
// compensator of every axis and answers with the command segment now due.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "quell.h"
#include "quell/codec/json_codec.hpp"
#include "quell/streaming.hpp"
#include "stream_learning.hpp"

namespace quell::dds {

class StreamSession {
 public:
  explicit StreamSession(std::string stream_id) : stream_id_(std::move(stream_id)) {}

  /// The answer to `segment` (never throws; errors become a status, see quell.idl).
  CommandSegment process(const TrajectorySegment& segment, const codec::PlantResolver& plants);
  /// Takes a measurement for online learning; a refusal (see quell.idl MeasurementStatus)
  /// is returned and changes nothing. Fits run through `run`.
  std::optional<MeasurementStatus> measure(const MeasurementSegment& segment,
                                           const StreamLearning::FitRunner& run);
  /// The answer when the stream is closed from outside ("closed": timeout, controller gone).
  CommandSegment close(const std::string& why);

  /// One step of the work the next segments would do (see StreamingCompensator::work_ahead),
  /// one axis at a time; false when there is none. Between segments, on the same thread.
  bool work_ahead();
  /// Whether work_ahead() would do anything now; most gaps between segments have nothing to
  /// do, and a thread woken for nothing competes with the reply's delivery for the cores.
  bool wants_work_ahead();

  /// Finished, failed or closed: the session can be dropped.
  bool ended() const { return ended_; }
  bool opened() const { return !axes_.empty(); }

 private:
  void open(const TrajectorySegment& first, const codec::PlantResolver& plants);
  void check_samples(const TrajectorySegment& segment) const;
  /// The answer to segment `sequence` (delay W once the stream is set up, else 0).
  CommandSegment answer(std::uint64_t sequence, std::string status) const;

  std::string stream_id_;
  std::uint64_t expected_sequence_ = 0;
  double sample_time_s_ = 0;
  std::vector<StreamingCompensator> axes_;
  std::unique_ptr<StreamLearning> learning_;  ///< only when segment 0 opted in
  std::uint64_t emitted_ = 0;
  std::size_t next_axis_ = 0;  ///< work_ahead() builds for the axes in turn
  bool build_ahead_ = false;   ///< work_ahead() may still build a window before the next segment
  bool ended_ = false;
};

}  // namespace quell::dds
