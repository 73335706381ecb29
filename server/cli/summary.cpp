#include "summary.hpp"

#include <cstdio>
#include <string>

#include "quell/codec/enums.hpp"

namespace quell::cli {
namespace {

// "1.234e-02 -> 5.678e-05 (217x smaller)"; errors are in the job's position units.
std::string before_after(double before, double after) {
  char text[96];
  if (after > 0 && before > 0) {
    std::snprintf(text, sizeof text, "%.4e -> %.4e (%.3gx %s)", before, after,
                  before >= after ? before / after : after / before,
                  before >= after ? "smaller" : "LARGER");
  } else {
    std::snprintf(text, sizeof text, "%.4e -> %.4e", before, after);
  }
  return text;
}

}  // namespace

void print_summary(const CompensationResult& result, std::ostream& out) {
  for (const AxisResult& axis : result.axes) {
    const AxisMetrics& m = axis.metrics;
    out << "axis " << axis.name << ": rms error "
        << before_after(m.uncompensated_rms_error, m.rms_error) << ", max error "
        << before_after(m.uncompensated_max_error, m.max_error) << '\n';
  }
  if (result.contour) {
    const ContourMetrics& c = *result.contour;
    out << "contour: rms error " << before_after(c.uncompensated_rms_error, c.rms_error)
        << ", max error " << before_after(c.uncompensated_max_error, c.max_error) << '\n';
  }
  if (result.spline_search) {  // claim 8: what the search chose, from how many candidates
    const SplineSearchReport& s = *result.spline_search;
    out << "spline search (" << s.mode << "): " << s.chosen_control_points << " control points of "
        << s.trajectory.size() << " candidate" << (s.trajectory.size() == 1 ? "" : "s")
        << (s.target_rms ? (s.target_met ? ", target met" : ", target NOT met") : "") << '\n';
  }
  char solver[64];
  std::snprintf(solver, sizeof solver, ", %d iteration%s, %.1f ms", result.solver.iterations,
                result.solver.iterations == 1 ? "" : "s", result.solver.solve_ms);
  out << "solver: " << codec::enum_to_string(result.solver.status) << solver;
  if (!result.solver.message.empty()) out << " (" << result.solver.message << ")";
  out << '\n';
}

}  // namespace quell::cli
