// Where a limited look-ahead window starts and ends, and which columns it frees, sees as known
// and commits (internal): one rule for the SISO window engine and the coupled joint windows.
#pragma once

#include <algorithm>

#include "quell/lookahead.hpp"

namespace quell::detail {

/// The window over samples [k0, k1): free columns [committed, c1), known columns [kc0,
/// committed) still active at k0; afterwards [committed, next) are committed and the next
/// window starts at k0_next.
struct WindowPlan {
  long k0 = 0, committed = 0;  // the window starts here with these columns committed
  long k1 = 0, c1 = 0, kc0 = 0, next = 0, k0_next = 0;
  bool operator==(const WindowPlan&) const = default;
};

/// `columns`: the spline's column count; `end`: the sample count (LONG_MAX while a stream goes
/// on); `oldest`: the first column still held (known columns are not searched before it).
inline WindowPlan plan_window(const ColumnSource& cols, long columns, long end, long oldest,
                              const WindowSettings& settings, long k0, long committed) {
  WindowPlan p{k0, committed};
  const long R = end, degree_plus_1 = cols.degree() + 1;
  p.k1 = std::min(R, k0 + settings.window_samples);
  const long k1 = p.k1;
  // Free columns [committed, c1): those with at least one knot span of their support in
  // [k0, k1). A column that only grazes the window end barely moves its output and would
  // make the window's normal matrix singular; it stays free for the next window.
  long c1 = committed;
  while (c1 < columns && cols.start(c1) + (cols.end(c1) - cols.start(c1)) / degree_plus_1 < k1)
    ++c1;
  c1 = std::max(c1, committed + 1);
  if (k1 == R) c1 = columns;
  long kc0 = committed;  // known columns [kc0, committed): still active at k0
  while (kc0 > oldest && cols.end(kc0 - 1) > k0) --kc0;
  // Commit the columns whose support ends in the first B samples (at least one).
  long next = committed + 1;
  while (next < c1 && cols.end(next) <= k0 + settings.commit_samples) ++next;
  if (k1 == R) next = columns;
  p.c1 = c1, p.kc0 = kc0, p.next = next;
  p.k0_next = next < columns ? cols.start(next) : R;
  return p;
}

}  // namespace quell::detail
