// Chosen B-spline parameters (claim 8): the fewest control points that reach a target error,
// or adaptive knots refined where the error concentrates. C2 "spline" with
// "control_points": "auto" or "knots": "adaptive"; the report is C3 "spline_search".
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace quell {

struct CompensationJob;
struct CompensationResult;

/// At most this many candidate solves per search (each is a whole job's solve).
inline constexpr int kMaxSplineSearchCandidates = 128;
/// At most this many candidates x samples x axes per search: the time the search may take is
/// about this many samples solved (seed job: 2 x 10^4 per candidate).
inline constexpr double kMaxSplineSearchSampleSolves = 5e7;

/// One solve of the search.
struct SplineSearchStep {
  int control_points = 0;              ///< the C2 count (the move's; the settle hold adds its own)
  std::optional<double> rms_error;     ///< worst axis; empty when the solve failed
  std::string status = "optimal";      ///< the solver status of this candidate
  std::vector<double> inserted_knots;  ///< adaptive: knots added before this solve, in [0, 1]
};

/// What the search chose and how it got there.
struct SplineSearchReport {
  std::string mode;                  ///< "control_points" (auto count) or "adaptive_knots"
  std::optional<double> target_rms;  ///< as asked, position units
  bool target_met = false;           ///< the chosen spline's worst-axis RMS <= target_rms
  int min_control_points = 0;        ///< auto: the scanned range; adaptive: the start count
  int max_control_points = 0;        ///< the budget
  int chosen_control_points = 0;     ///< auto: the C2 count; adaptive: knots.size() - degree - 1
  std::vector<double> knots;         ///< the chosen knot vector over move + hold, in [0, 1]
  std::vector<SplineSearchStep> trajectory;  ///< every solve, in order
};

namespace detail {
/// The search rules, called by validate(job) when job.spline.search is set: refuses with the
/// C2 field ("spline.max_control_points", "lookahead.mode", ...) and validates the job at the
/// extreme candidates.
void validate_spline_search(const CompensationJob& job);
/// Runs the search (the job is valid): every candidate through compensate() itself, so
/// limits, initial conditions and the settle hold count in each candidate's error.
CompensationResult compensate_with_spline_search(const CompensationJob& job,
                                                 const std::function<bool(double)>& progress);
/// The job with the search replaced by the concrete count of the widest candidate (for
/// estimate_memory: the search holds one candidate being solved and the best kept).
CompensationJob widest_spline_candidate(const CompensationJob& job);
}  // namespace detail

}  // namespace quell
