// Toolpaths from CAM: G-code and polylines read into moves in machine coordinates (mm, s).
//
// The reader is pure (text in, moves out). Units inside are millimetres and seconds whatever
// the program says (G20 is converted); positions are machine coordinates (G92 offsets and
// G91 increments applied). Axes are X, Y, Z (the path) and E (an extruder, carried along).
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Dense>

#include "quell/error.hpp"

namespace quell {

/// Axis order of every per-axis array of a toolpath.
inline constexpr int kToolpathAxes = 4;
enum class ToolpathAxis { kX = 0, kY = 1, kZ = 2, kE = 3 };
/// "x", "y", "z", "e".
const char* toolpath_axis_name(int axis);

/// A position of all toolpath axes, mm.
using ToolpathPoint = std::array<double, kToolpathAxes>;

enum class MoveKind { kRapid, kLinear, kArc, kDwell };

/// A circular arc or helix (G2/G3): the point at angle phi is
/// center + radius (cos(phi) u + sin(phi) v) + w rise (phi - start_angle) / sweep.
struct ArcGeometry {
  Eigen::Vector3d center;  ///< in the plane of the start point, mm
  Eigen::Vector3d u, v;    ///< the plane's axes (G17: X, Y; G18: Z, X; G19: Y, Z)
  Eigen::Vector3d w;       ///< u x v, the helix axis
  double radius = 0;       ///< mm
  double start_angle = 0;  ///< rad, of the start point
  double sweep = 0;        ///< rad, > 0 counter-clockwise about w (G3), < 0 clockwise (G2)
  double rise = 0;         ///< helix travel along w over the sweep, mm

  Eigen::Vector3d at(double fraction) const;  ///< point at fraction 0..1 of the sweep
  double length() const;                      ///< sqrt((radius sweep)^2 + rise^2), mm
};

struct ToolpathMove {
  MoveKind kind = MoveKind::kLinear;
  int line = 0;                    ///< 1-based source line (polyline: 1-based point index)
  ToolpathPoint start{};           ///< machine coordinates, mm
  ToolpathPoint end{};             ///< machine coordinates, mm
  double feed_mm_s = 0;            ///< programmed feed (F / 60); 0 for a rapid (the machine's)
  std::optional<ArcGeometry> arc;  ///< kArc only
  double dwell_s = 0;              ///< kDwell only
};

/// A word or command the planner does not act on (M, T, S, G28, extended commands): kept in
/// order with the position in the program where it stood, so it can be emitted again.
struct PassthroughCommand {
  int line = 0;                 ///< 1-based source line
  std::string text;             ///< the words as written, comments removed
  std::size_t before_move = 0;  ///< index of the first move after it in Toolpath::moves
  /// The machine waits at rest there (M109, M190, M400, G28, ...): the plan stops there.
  bool waits = false;
};

struct Toolpath {
  std::vector<ToolpathMove> moves;
  std::vector<PassthroughCommand> passthrough;
  std::vector<std::string> notes;               ///< what the reader assumed ("G28 at line 3: ...")
  std::array<bool, kToolpathAxes> axis_used{};  ///< an axis some move changes
  ToolpathPoint start{};                        ///< where the path starts (the home position)
};

/// Travel of one axis, machine coordinates, mm.
struct AxisTravel {
  double min = 0;
  double max = 0;
};

/// What the reader must know of the machine.
struct GcodeReadOptions {
  /// Axes the machine has; a program that moves another one is refused.
  std::array<bool, kToolpathAxes> axis_present{true, true, true, true};
  /// Travel per axis (none: unbounded); a move past it is refused.
  std::array<std::optional<AxisTravel>, kToolpathAxes> travel{};
  /// Position at the program start and after G28 (per homed axis), mm.
  ToolpathPoint home{};
  /// An arc is refused when the radii to its start and end differ by more than both of these
  /// (then the centre is moved onto the chord's bisector, within the tolerance).
  double arc_tolerance_mm = 0.002;
  double arc_relative_tolerance = 0.001;
  /// Longest program read, lines.
  std::size_t max_lines = 5'000'000;
};

/// A G-code error: the 1-based line and the word at fault. field() is "" (callers prefix
/// the path of the G-code text with at()); problem() starts with "line L, word 'W': ".
class GcodeError : public InvalidInput {
 public:
  GcodeError(std::string field, int line, std::string word, const std::string& problem);
  int line() const noexcept { return line_; }
  const std::string& word() const noexcept { return word_; }
  const std::string& detail() const noexcept { return detail_; }
  /// The same error under an enclosing field ("toolpath.gcode").
  GcodeError at(const std::string& prefix) const;

 private:
  int line_;
  std::string word_;
  std::string detail_;
};

/// Reads a G-code program. Understood: G0 G1 G2 G3 (I J K or R; P turns; full circles;
/// helices), G4 (P ms or S s), G17 G18 G19, G20 G21, G90 G91, G92, F, N, comments (';' and
/// parentheses), M82/M83 (absolute/relative E). Carried as PassthroughCommand and reported:
/// other M words, T, S, G28 (planned as a rapid to `home`), G29, extended commands
/// (SET_VELOCITY_LIMIT ...). Refused with GcodeError: unknown G words, unsupported axis
/// letters, arcs whose radius does not fit their end point, R-form full circles, a feed move
/// without F, moves past the travel, malformed numbers.
Toolpath read_gcode(std::string_view text, const GcodeReadOptions& options = {});

/// A polyline {"points": [[x, y, z(, e)], ...], "feed"}: G1 moves from each point to the next
/// at feed_mm_s, the first point reached by a rapid from `home`. InvalidInput fields
/// "points[i]", "feed".
Toolpath toolpath_from_polyline(const std::vector<ToolpathPoint>& points, double feed_mm_s,
                                const GcodeReadOptions& options = {});

}  // namespace quell
