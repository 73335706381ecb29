// The planner's stages (path_segments.cpp, path_profile.cpp, path_smoothing.cpp).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include <Eigen/Dense>

#include "quell/path_planner.hpp"
#include "quell/toolpath.hpp"

namespace quell::detail {

enum class SegmentType { kLine, kArc, kExtrude, kDwell };

/// One piece of the planned path, parametrized by its arc length s in [0, length] (E-only
/// moves by |delta E|).
struct PathSegment {
  SegmentType type = SegmentType::kLine;
  std::size_t move = 0;  ///< the last source move it stands for
  Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), p1 = Eigen::Vector3d::Zero();  ///< kLine
  std::optional<ArcGeometry> arc;                                              ///< kArc
  double e0 = 0, e1 = 0;  ///< E at the ends, mm
  double length = 0;      ///< mm
  double dwell_s = 0;     ///< kDwell
  double feed = 0;        ///< programmed path speed, mm/s
  bool blend = false;     ///< a corner blend the planner inserted
  /// max |dx_i/ds| (T_i) and max |d^2 x_i / ds^2| (N_i, 1/mm) over the segment: axis i's
  /// velocity is T_i v and its acceleration at most N_i v^2 + T_i |dv/dt|.
  std::array<double, kToolpathAxes> tangent{}, curvature{};
  double cap = 0;          ///< highest path speed on the segment, mm/s
  double entry_limit = 0;  ///< highest speed at its start junction, mm/s
  double start_zone = 0;   ///< length at its start planned at half acceleration, mm
  double end_zone = 0;     ///< the same at its end

  Eigen::Vector3d position(double s) const;
  double extruder(double s) const;
  /// d(x, y, z, e)/ds at s (unit XYZ tangent; E rate).
  std::array<double, kToolpathAxes> direction(double s) const;
};

/// Segments of the toolpath: zero moves dropped, short collinear lines merged, corners between
/// lines blended, per-axis bounds, caps and junction limits set. Counts go into `plan`.
std::vector<PathSegment> build_segments(const Toolpath& path, const MachineKinematics& machine,
                                        PlannedToolpath& plan);

/// The feed profile over the segments, sampled at machine.sample_time_s into `plan`
/// (position, path_speed, move_end_sample, duration_s). Throws TooManySamples.
void sample_profile(const std::vector<PathSegment>& segments, const Toolpath& path,
                    const MachineKinematics& machine, PlannedToolpath& plan);

/// The S-curve: every axis through a moving average of K samples (path_planner.hpp).
void smooth_s_curve(const Toolpath& path, const MachineKinematics& machine, PlannedToolpath& plan);

}  // namespace quell::detail
