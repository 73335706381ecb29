// Streaming limited look-ahead FBS in the ruckig style: feed desired samples as they arrive,
// receive the compensated command with a fixed preview delay. Memory stays bounded whatever
// the stream's length.
#pragma once

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "quell/job.hpp"
#include "quell/plant.hpp"

namespace quell {

struct StreamSettings {
  double sample_time_s = 0;        ///< Ts, s
  int degree = 5;                  ///< spline degree m
  int knot_spacing_samples = 100;  ///< uniform knot spacing h, whole samples
  long window_samples = 2000;      ///< W; also the preview delay of the command
  long commit_samples = 1000;      ///< B <= W
  int initial_derivatives = 2;  ///< command derivatives 0..k at t=0 equal the desired's; -1: none
  Limits limits;                ///< command and output velocity/acceleration/jerk limits
  bool warm_start = true;       ///< see WindowSettings::warm_start
  /// Committed command history kept for update_plant(), s (rounded to whole samples); 0 keeps
  /// none (no per-push work) and update_plant() is refused.
  double history_s = 3.0;
};

/// One axis. The spline is clamped at the start and uniform after; the stream's end needs no
/// clamping because the columns past the last sample simply stay unused.
class StreamingCompensator {
 public:
  /// Validates (throws InvalidInput naming the field) and discretizes the plant.
  StreamingCompensator(const PlantModel& plant, const StreamSettings& settings);
  ~StreamingCompensator();
  StreamingCompensator(StreamingCompensator&&) noexcept;
  StreamingCompensator& operator=(StreamingCompensator&&) noexcept;

  /// Feeds desired samples and appends to `command` every command sample now due: sample k is
  /// emitted once desired sample k + delay_samples() has arrived.
  SolverStatus push(std::span<const double> desired, std::vector<double>& command);

  /// End of the stream: solves the rest and appends all remaining command samples.
  SolverStatus finish(std::vector<double>& command);

  /// Does now, in one small step, work that a later push() or finish() would do: solves a
  /// window whose samples have all arrived, or (with `build`) builds the matrices of one of
  /// the next windows that no earlier window built (the first windows of a stream). For the
  /// idle time between segments: a push then only emits. Returns false when there is nothing
  /// left to do. Never changes the command; a window that fails is reported by the next
  /// push() or finish().
  bool work_ahead(bool build = true);
  /// Whether work_ahead(build) would do anything now (cheap: it builds and solves nothing).
  bool has_work_ahead(bool build = true);

  /// Uses `plant` (validated and discretized first; throws InvalidInput naming the field and
  /// changes nothing on bad input) from the next window on. The plant state at that window's
  /// start is rebuilt by simulating the new model over the retained command history (see
  /// StreamSettings::history_samples). Returns the first command sample of the new revision:
  /// the samples before it are final, computed with the previous models.
  long update_plant(const PlantModel& plant);
  /// 0 initially, +1 per update_plant().
  int model_revision() const;
  /// The revision of the model whose window committed the last coefficients of command sample
  /// `sample` (the latest 64 updates are remembered; older samples report the oldest of them).
  int revision_of(long sample) const;

  long delay_samples() const;
  long received_samples() const;
  long emitted_samples() const;
  const std::string& message() const;  ///< why the last call did not return kOptimal
  /// Samples and coefficients held inside; stays bounded however long the stream runs.
  std::size_t retained_values() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace quell
