// How long a re-read G-code move takes at its own feed: what the writer's moves must add up to.
#pragma once

#include <cmath>

#include "quell/toolpath.hpp"

namespace quell::testing {

/// A linear move takes its XYZ length / F (an E-only move |dE| / F); any other move its dwell.
inline double move_duration(const ToolpathMove& m) {
  if (m.kind != MoveKind::kLinear) return m.dwell_s;
  const double xyz =
      std::hypot(m.end[0] - m.start[0], m.end[1] - m.start[1], m.end[2] - m.start[2]);
  return (xyz > 0 ? xyz : std::abs(m.end[3] - m.start[3])) / m.feed_mm_s;
}

}  // namespace quell::testing
