// Chosen B-spline parameters (claim 8): an exhaustive scan of control point counts, or knot
// insertion where the squared tracking error concentrates. Every candidate is a whole
// compensate() of the job, so limits, initial conditions and the settle hold are in its error.
#include "quell/spline_search.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "job_spline.hpp"
#include "quell/error.hpp"
#include "quell/job.hpp"

namespace quell {
namespace {

using SearchMode = SplineSearchSpec::Mode;

/// Adaptive knots split only spans of at least this many sample intervals, so that both halves
/// keep samples of their own (Schoenberg-Whitney, checked again by make_spline).
constexpr double kMinSplitSamples = 4;
/// Adaptive knots insert at most spans / kSpansPerInsertion knots per step (at least one).
constexpr int kSpansPerInsertion = 8;

const char* count_field(SearchMode mode) {
  return mode == SearchMode::kControlPoints ? "spline.control_points" : "spline.knots";
}

/// The C2 count the job would get by default (one per 200 samples of the move).
int default_move_count(const CompensationJob& job) {
  const int move = static_cast<int>(job.axes.front().desired.size());
  return std::max(job.spline.degree + 1,
                  (move + kDefaultSamplesPerControlPoint / 2) / kDefaultSamplesPerControlPoint);
}

/// The job without its search: the first candidate of either mode.
CompensationJob concrete(const CompensationJob& job) {
  CompensationJob c = job;
  c.spline.search.reset();
  return c;
}

/// Auto: the scanned counts [first, last] (C2 counts). Adaptive: the start spline's count over
/// the horizon and the budget.
struct Range {
  int first = 0;
  int last = 0;
  int candidates() const { return last - first + 1; }  // adaptive: one knot per step at worst
};

Range search_range(const CompensationJob& job) {
  const SplineSearchSpec& s = *job.spline.search;
  if (s.mode == SearchMode::kControlPoints) {
    const int first = s.min_control_points.value_or(job.spline.degree + 1);
    return {first, s.max_control_points.value_or(std::max(first, 2 * default_move_count(job)))};
  }
  const int start = detail::job_spline(concrete(job)).control_points();
  return {start, s.max_control_points.value_or(2 * start)};
}

double worst_axis_rms(const CompensationResult& r) {
  double worst = 0;
  for (const AxisResult& a : r.axes) worst = std::max(worst, a.metrics.rms_error);
  return worst;
}

/// Rethrows a problem of the concrete job at the extreme candidate under the search's field.
void validate_candidate(const CompensationJob& candidate, const char* field) {
  try {
    validate(candidate);
  } catch (const InvalidInput& e) {
    if (e.field().rfind("spline", 0) != 0) throw;
    const std::string which = candidate.spline.control_points
                                  ? "the candidate with " +
                                        std::to_string(*candidate.spline.control_points) +
                                        " control points"
                                  : std::string("the start spline");
    throw InvalidInput(field, which + " is invalid: " + e.problem());
  }
}

/// Knots to insert: midpoints of the spans (between distinct knots) holding the largest sum
/// over the axes of the squared error, at most `room` and spans / kSpansPerInsertion of them.
std::vector<double> knots_to_insert(const std::vector<double>& knots, const CompensationResult& r,
                                    int room) {
  std::vector<double> breaks(knots);
  breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());
  const int spans = static_cast<int>(breaks.size()) - 1;
  std::vector<double> energy(spans, 0.0);
  const Eigen::Index samples = r.axes.front().desired.size();
  const double E = static_cast<double>(samples - 1);
  int span = 0;
  for (Eigen::Index k = 0; k < samples; ++k) {
    const double xi = static_cast<double>(k) / E;
    while (span + 1 < spans && xi >= breaks[span + 1]) ++span;
    for (const AxisResult& a : r.axes) {
      const double e = a.desired(k) - a.predicted_output(k);
      energy[span] += e * e;
    }
  }
  std::vector<int> order;
  for (int j = 0; j < spans; ++j)
    if ((breaks[j + 1] - breaks[j]) * E >= kMinSplitSamples && energy[j] > 0) order.push_back(j);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return energy[a] > energy[b]; });
  const int take =
      std::min({room, std::max(1, spans / kSpansPerInsertion), static_cast<int>(order.size())});
  std::vector<double> inserted;
  for (int i = 0; i < take; ++i)
    inserted.push_back(0.5 * (breaks[order[i]] + breaks[order[i] + 1]));
  std::sort(inserted.begin(), inserted.end());
  return inserted;
}

/// The candidates in turn (one in memory at a time), then the chosen one as a whole job.
class Search {
 public:
  Search(const CompensationJob& job, const std::function<bool(double)>& progress)
      : job_(job), progress_(progress), candidate_(concrete(job)), range_(search_range(job)) {
    candidate_.compare.clear();  // baselines once, on the chosen spline
    const SplineSearchSpec& s = *job.spline.search;
    report_.mode = s.mode == SearchMode::kControlPoints ? "control_points" : "adaptive_knots";
    report_.target_rms = s.target_rms;
    report_.min_control_points = range_.first;
    report_.max_control_points = range_.last;
  }

  CompensationResult run() {
    const auto t0 = std::chrono::steady_clock::now();
    const bool finished =
        job_.spline.search->mode == SearchMode::kControlPoints ? scan_counts() : refine_knots();
    if (!finished) return std::move(current_);  // cancelled
    CompensationResult out;
    if (best_rms_) {  // the chosen spline once more, as a whole job: contour and baselines
      candidate_.spline.control_points = best_count_;
      candidate_.spline.knots = best_knots_;
      candidate_.compare = job_.compare;
      const Spline chosen = detail::job_spline(candidate_);
      report_.chosen_control_points = best_count_.value_or(chosen.control_points());
      report_.knots = chosen.knots;
      out = compensate(candidate_, [&](double f) {
        return !progress_ || progress_(std::min(1.0, (range_.candidates() + f) / total()));
      });
      if (report_.target_rms && !report_.target_met)
        append_message(out, "spline search: no candidate reaches target_rms " +
                                std::to_string(*report_.target_rms) +
                                "; chose the lowest worst-axis RMS error " +
                                std::to_string(*best_rms_));
    } else {  // no candidate solved: the last one's failure
      out = std::move(current_);
      append_message(out, "spline search: no candidate solved");
    }
    out.solver.solve_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    out.solver.iterations += iterations_;
    out.spline_search = std::move(report_);
    return out;
  }

 private:
  double total() const { return range_.candidates() + 1.0; }

  /// Auto count: every count from the first up, stopping at the first that meets the target,
  /// so the chosen one is the smallest in the range that does (RMS is not monotone in n).
  bool scan_counts() {
    for (int n = range_.first; n <= range_.last; ++n) {
      candidate_.spline.control_points = n;
      if (!solve({})) return false;
      if (report_.target_met) break;
    }
    return true;
  }

  /// Adaptive knots: from the start spline, knots inserted where the error concentrates, until
  /// the target or the budget.
  bool refine_knots() {
    candidate_.spline.knots = detail::job_spline(candidate_).knots;  // over move + hold
    candidate_.spline.control_points.reset();
    std::vector<double> inserted;
    for (int step = 0; step < kMaxSplineSearchCandidates; ++step) {
      try {
        if (!solve(inserted)) return false;
      } catch (const InvalidInput&) {  // a refined vector make_spline refuses: keep the best
        if (step == 0) throw;          // the start was validated with the job
        break;
      }
      if (report_.target_met || !current_.succeeded()) break;
      const int count =
          static_cast<int>(candidate_.spline.knots.size()) - candidate_.spline.degree - 1;
      inserted = knots_to_insert(candidate_.spline.knots, current_, range_.last - count);
      if (inserted.empty()) break;
      std::vector<double>& knots = candidate_.spline.knots;
      knots.insert(knots.end(), inserted.begin(), inserted.end());
      std::sort(knots.begin(), knots.end());
    }
    return true;
  }

  /// One candidate; false when cancelled.
  bool solve(const std::vector<double>& inserted) {
    const int index = static_cast<int>(report_.trajectory.size());
    current_ = detail::compensate_axes(
        candidate_,
        [&](double f) { return !progress_ || progress_(std::min(1.0, (index + f) / total())); },
        /*with_contour=*/false);
    if (current_.solver.status == SolverStatus::kCancelled) return false;
    iterations_ += current_.solver.iterations;
    SplineSearchStep step;
    step.control_points =
        candidate_.spline.control_points.value_or(detail::job_spline(candidate_).control_points());
    step.status = to_string(current_.solver.status);
    step.inserted_knots = inserted;
    if (current_.succeeded()) {
      const double rms = worst_axis_rms(current_);
      step.rms_error = rms;
      const bool meets = report_.target_rms && rms <= *report_.target_rms;
      if (!best_rms_ || rms < *best_rms_ || meets) {  // ties keep the smaller spline
        best_rms_ = rms;
        best_count_ = candidate_.spline.control_points;
        best_knots_ = candidate_.spline.knots;
      }
      report_.target_met = meets;
    }
    report_.trajectory.push_back(std::move(step));
    return true;
  }

  static void append_message(CompensationResult& r, const std::string& text) {
    r.solver.message += (r.solver.message.empty() ? "" : "; ") + text;
  }

  const CompensationJob& job_;
  const std::function<bool(double)>& progress_;
  CompensationJob candidate_;
  Range range_;
  SplineSearchReport report_;
  CompensationResult current_;  ///< the candidate last solved (adaptive reads its errors)
  std::optional<double> best_rms_;
  std::optional<int> best_count_;
  std::vector<double> best_knots_;
  int iterations_ = 0;
};

}  // namespace

namespace detail {

void validate_spline_search(const CompensationJob& job) {
  const SplineSpec& spec = job.spline;
  const SplineSearchSpec& s = *spec.search;
  const char* field = count_field(s.mode);
  if (job.axes.empty()) throw InvalidInput("axes", "must list at least one axis");
  if (!spec.weights.empty())
    throw InvalidInput("spline.weights",
                       "NURBS weights need a fixed control point count: a spline search cannot "
                       "use them");
  if (spec.knot_spacing_samples || (s.mode == SearchMode::kControlPoints && !spec.knots.empty()))
    throw InvalidInput(field,
                       "a spline search cannot be combined with knot_spacing_samples "
                       "or explicit knots");
  if (s.mode == SearchMode::kControlPoints && spec.control_points)
    throw InvalidInput(field, "\"auto\" searches the count: give no number with it");
  if (s.mode == SearchMode::kAdaptiveKnots && s.min_control_points)
    throw InvalidInput("spline.min_control_points",
                       "only with control_points \"auto\"; adaptive knots start from "
                       "control_points");
  if (job.lookahead.mode != LookaheadMode::kFull)
    throw InvalidInput("lookahead.mode",
                       "a spline search (control_points \"auto\", knots \"adaptive\") needs full "
                       "look-ahead: its candidates are compared over the whole trajectory");
  for (const AxisJob& axis : job.axes)
    if (axis.learning)
      throw InvalidInput(field,
                         "a spline search cannot learn from an earlier run (learn_from): the "
                         "learning step's control points belong to one fixed spline");
  if (s.target_rms && !(std::isfinite(*s.target_rms) && *s.target_rms > 0))
    throw InvalidInput("spline.target_rms", "must be a number > 0 (position units)");
  // The start spline (adaptive) or the smallest count must be valid before the range is read.
  CompensationJob first = concrete(job);
  if (s.mode == SearchMode::kControlPoints) {
    const int lo = s.min_control_points.value_or(spec.degree + 1);
    if (lo < spec.degree + 1)
      throw InvalidInput("spline.min_control_points",
                         "must be at least degree + 1 = " + std::to_string(spec.degree + 1) +
                             ", got " + std::to_string(lo));
    first.spline.control_points = lo;
  }
  validate_candidate(first,
                     s.mode == SearchMode::kControlPoints ? "spline.min_control_points" : field);
  const Range range = search_range(job);
  if (range.last < range.first)
    throw InvalidInput("spline.max_control_points",
                       "must be at least " +
                           std::string(s.mode == SearchMode::kControlPoints
                                           ? "min_control_points"
                                           : "the start spline's control points") +
                           " (" + std::to_string(range.first) + "), got " +
                           std::to_string(range.last));
  const double samples = static_cast<double>(job.axes.front().desired.size()) +
                         std::round(job.settle_s / job.sample_time_s);
  const double work = range.candidates() * samples * static_cast<double>(job.axes.size());
  if (range.candidates() > kMaxSplineSearchCandidates || work > kMaxSplineSearchSampleSolves)
    throw InvalidInput("spline.max_control_points",
                       "the search may solve " + std::to_string(range.candidates()) +
                           " candidates of " + std::to_string(static_cast<long long>(samples)) +
                           " samples x " + std::to_string(job.axes.size()) + " axes; at most " +
                           std::to_string(kMaxSplineSearchCandidates) + " candidates and " +
                           std::to_string(static_cast<long long>(kMaxSplineSearchSampleSolves)) +
                           " sample solves: narrow [min_control_points, max_control_points]");
  if (s.mode == SearchMode::kControlPoints) {
    CompensationJob last = concrete(job);
    last.spline.control_points = range.last;
    validate_candidate(last, "spline.max_control_points");
  }
}

CompensationJob widest_spline_candidate(const CompensationJob& job) {
  // Adaptive: the budget counts the horizon's control points; as a C2 count it over-estimates
  // with a settle hold, which is the safe side.
  CompensationJob widest = concrete(job);
  widest.spline.knots.clear();
  widest.spline.control_points = search_range(job).last;
  return widest;
}

CompensationResult compensate_with_spline_search(const CompensationJob& job,
                                                 const std::function<bool(double)>& progress) {
  validate(job);
  return Search(job, progress).run();
}

}  // namespace detail
}  // namespace quell
