// Internal pieces of the G-code reader shared by its files.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Dense>

#include "quell/toolpath.hpp"

namespace quell::detail {

/// The three arc planes, as their G word numbers.
enum class ArcPlane { kXY = 17, kZX = 18, kYZ = 19 };

/// What a G2/G3 block says, in machine coordinates (mm).
struct ArcRequest {
  ArcPlane plane = ArcPlane::kXY;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d end = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> center_offset;  ///< I J K (unused plane axis must be 0)
  std::optional<double> radius;                  ///< R (< 0: the arc longer than half a turn)
  bool clockwise = false;                        ///< G2
  int turns = 1;                                 ///< P
  double tolerance_mm = 0.002;
  double relative_tolerance = 0.001;
};

/// Why an arc was refused: the word at fault and the problem.
struct ArcProblem {
  std::string word;
  std::string message;
};

/// The geometry of the arc, or throws ArcProblem. Radius mismatch: refused beyond both
/// tolerances, otherwise the centre moves onto the chord's bisector.
ArcGeometry make_arc(const ArcRequest& request);

/// Lowest and highest value of coordinate `axis` (0..2) over the arc, mm.
std::pair<double, double> arc_extent(const ArcGeometry& arc, int axis);

/// "12.5" as written for messages (shortest round trip).
std::string format_mm(double value);

}  // namespace quell::detail
