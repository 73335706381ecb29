// Toolpath -> desired trajectory of every axis at the sample time (feed planning).
//
// The path keeps its exact lines, arcs and helices. A corner between two lines is replaced by
// the circular blend of the junction-deviation model (Grbl/Marlin; Klipper's square corner
// velocity): the arc tangent to both lines that passes `junction_deviation_mm` from the corner,
// taken at v = sqrt(a R) with R = delta sin(theta/2) / (1 - sin(theta/2)), theta the angle
// between the reversed incoming and the outgoing direction, so its speed is the classic corner
// speed sqrt(a delta sin(theta/2) / (1 - sin(theta/2))). Tangent junctions do not slow down.
//
// The feed profile is planned along the path over a grid in arc length with a forward and a
// backward pass (look-ahead over the whole program): acceleration-limited, each cell at
// constant path acceleration, every per-axis velocity and acceleration limit respected
// including the centripetal part on arcs. Profile kSCurve then runs every axis through a
// moving average of K samples, K = max over axes of ceil(2 a_i / (j_i Ts)): the per-axis jerk
// is then at most j_i and velocity and acceleration stay within their limits (an average of
// values within a bound stays within it), at the price of K - 1 samples of delay and corners
// rounded a little more (reported as max_smoothing_deviation_mm).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "quell/toolpath.hpp"

namespace quell {

/// Limits of one axis.
struct AxisKinematics {
  double velocity = 0;         ///< mm/s, > 0
  double acceleration = 0;     ///< mm/s^2, > 0
  std::optional<double> jerk;  ///< mm/s^3; needed by every moving axis for kSCurve
};

enum class FeedProfile { kTrapezoid, kSCurve };

struct MachineKinematics {
  std::array<AxisKinematics, kToolpathAxes> axes;  ///< x y z e
  double sample_time_s = 0.001;                    ///< Ts of the planned trajectory, s
  double junction_deviation_mm = 0.013;            ///< delta (Marlin's default 0.013 mm)
  double rapid_feed_mm_s = 0;                      ///< path speed of G0 (0: the axes' limits)
  FeedProfile profile = FeedProfile::kTrapezoid;
  /// Consecutive feed lines shorter than this are merged while every merged vertex stays
  /// within merge_tolerance_mm of the merged line (slicers write thousands of tiny moves).
  double merge_length_mm = 0.5;
  double merge_tolerance_mm = 0.001;
  /// Refused (TooManySamples) when the plan would be longer; checked before sampling.
  std::size_t max_samples = 10'000'000;
};

/// The plan would have more samples than MachineKinematics::max_samples.
class TooManySamples : public InvalidInput {
 public:
  using InvalidInput::InvalidInput;
};

struct PlannedToolpath {
  double sample_time_s = 0;
  FeedProfile profile = FeedProfile::kTrapezoid;  ///< as planned (MachineKinematics::profile)
  /// position[axis](k) at t = k Ts, machine coordinates, mm; every axis on one time base.
  std::array<Eigen::VectorXd, kToolpathAxes> position;
  Eigen::VectorXd path_speed;  ///< mm/s along the path (XYZ; E for E-only moves) per sample
  /// For each Toolpath move, the sample at which it ends (passthrough commands are due there).
  std::vector<std::size_t> move_end_sample;
  std::size_t segments = 0;      ///< lines, arcs and blends planned
  std::size_t merged_moves = 0;  ///< feed lines merged into their neighbours
  std::size_t blends = 0;        ///< corner blends inserted
  std::size_t stops = 0;         ///< junctions planned at speed 0 (reversals, E-only moves)
  double duration_s = 0;         ///< of the plan, s
  int smoothing_samples = 1;     ///< K of the S-curve (1: none)
  double max_smoothing_deviation_mm = 0;  ///< S-curve vs the trapezoid plan, delayed by (K-1)/2
  std::vector<std::string> notes;

  std::size_t samples() const { return static_cast<std::size_t>(path_speed.size()); }
};

/// Validates the kinematics (InvalidInput fields "axes[i].velocity", "sample_time_s",
/// "junction_deviation_mm", ...; axes named by their index in x y z e order).
void validate(const MachineKinematics& machine, const Toolpath& path);

/// Plans the toolpath. Throws InvalidInput for bad kinematics and TooManySamples when the
/// plan exceeds machine.max_samples.
PlannedToolpath plan_toolpath(const Toolpath& path, const MachineKinematics& machine);

}  // namespace quell
