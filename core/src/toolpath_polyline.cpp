// A polyline toolpath: a rapid to the first point, then G1 moves through the points.
#include <cmath>

#include "quell/toolpath.hpp"
#include "toolpath_detail.hpp"

namespace quell {

Toolpath toolpath_from_polyline(const std::vector<ToolpathPoint>& points, double feed_mm_s,
                                const GcodeReadOptions& options) {
  if (!(std::isfinite(feed_mm_s) && feed_mm_s > 0))
    throw InvalidInput("feed", "must be a number > 0 mm/s");
  if (points.size() < 2) throw InvalidInput("points", "needs at least 2 points");
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int a = 0; a < kToolpathAxes; ++a) {
      const double value = points[i][a];
      const std::string field = indexed(indexed("points", i), static_cast<std::size_t>(a));
      if (!std::isfinite(value)) throw InvalidInput(field, "must be a finite number");
      if (value != options.home[a] && !options.axis_present[a])
        throw InvalidInput(field, std::string("the machine has no axis ") + toolpath_axis_name(a));
      const auto& travel = options.travel[a];
      if (travel && (value < travel->min || value > travel->max)) {
        throw InvalidInput(field, std::string("axis ") + toolpath_axis_name(a) + " at " +
                                      detail::format_mm(value) + " mm is past its travel [" +
                                      detail::format_mm(travel->min) + ", " +
                                      detail::format_mm(travel->max) + "] mm");
      }
    }
  }
  Toolpath path;
  path.start = options.home;
  ToolpathPoint at = options.home;
  for (std::size_t i = 0; i < points.size(); ++i) {
    ToolpathMove move{.kind = i == 0 ? MoveKind::kRapid : MoveKind::kLinear,
                      .line = static_cast<int>(i + 1),
                      .start = at,
                      .end = points[i],
                      .feed_mm_s = i == 0 ? 0.0 : feed_mm_s};
    for (int a = 0; a < kToolpathAxes; ++a)
      path.axis_used[a] = path.axis_used[a] || move.end[a] != move.start[a];
    path.moves.push_back(move);
    at = points[i];
  }
  return path;
}

}  // namespace quell
