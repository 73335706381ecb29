// What compensate.cpp shares with the spline search: the spline of a concrete job (move +
// settle hold) and the solve without the contour metric.
#pragma once

#include "quell/bspline.hpp"
#include "quell/job.hpp"

namespace quell::detail {
/// make_spline over move + hold; a control point count describes the move. Throws InvalidInput
/// relative to "spline".
Spline job_spline(const CompensationJob& job);
/// compensate() of a concrete job; a search candidate skips the contour metric (a nearest-point
/// search, most of a seed-job candidate's time) and has no baselines.
CompensationResult compensate_axes(const CompensationJob& job, const ProgressCallback& progress,
                                   bool with_contour);
}  // namespace quell::detail
