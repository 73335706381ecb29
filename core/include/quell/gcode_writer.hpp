// A sampled trajectory -> G-code: G1 moves at whole multiples of the sample time, decimated to
// a chord tolerance, with F chosen so that constant-speed segments reproduce the timing.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Dense>

namespace quell {

struct GcodeAxisSeries {
  char letter = 'X';         ///< X, Y, Z or E
  Eigen::VectorXd position;  ///< at t = k Ts, mm
};

struct GcodeWriterInput {
  double sample_time_s = 0;           ///< Ts, s
  std::vector<GcodeAxisSeries> axes;  ///< equal lengths; X Y Z give the path, E is carried
  double chord_tolerance_mm = 0.001;  ///< max distance of any sample from its G1 segment
  /// Commands emitted when the trajectory reaches a sample (M104 ..., "sample" is forced to be
  /// a segment end).
  std::vector<std::pair<std::size_t, std::string>> passthrough;
  std::vector<std::string> header;     ///< comment lines, without the leading "; "
  std::size_t max_span_samples = 256;  ///< longest segment, samples (bounds the work)
};

struct GcodeWriterSummary {
  std::size_t moves = 0;        ///< G1 lines
  std::size_t dwells = 0;       ///< G4 lines (spans where nothing moves)
  double max_deviation_mm = 0;  ///< of a sample from its segment at the same time
};

/// Every sample k lies within chord_tolerance_mm (XYZ distance, and |E| separately) of the
/// point its segment reaches at t = k Ts when traversed at constant speed (time-interpolated).
/// Segment length L over n samples gets F = 60 L / (n Ts) (mm/min); a segment that moves
/// only E gets F from |delta E|; one that moves nothing is a G4 dwell. Throws
/// std::invalid_argument for series of unequal length or a tolerance <= 0.
std::string write_gcode(const GcodeWriterInput& input, GcodeWriterSummary* summary = nullptr);

}  // namespace quell
