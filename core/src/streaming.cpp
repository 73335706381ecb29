// Streaming compensator: uniform columns generated from one cardinal B-spline table (plus the
// m clamped start columns), the shared window engine, and a fixed-delay output queue.
#include "quell/streaming.hpp"

#include <cmath>
#include <deque>
#include <mutex>
#include <tuple>
#include <utility>

#include "quell/error.hpp"
#include "window_solver.hpp"

namespace quell {
namespace {

constexpr int kMaxOrder = 3;

using ColumnTables = std::vector<std::vector<std::vector<double>>>;  // [column <= m][order][k]

/// Columns of a spline clamped at sample 0 with knots every h samples afterwards, unbounded.
class UniformColumns : public ColumnSource {
 public:
  UniformColumns(int degree, int h, double ts)
      : m_(degree), h_(h), tables_(shared(degree, h, ts)) {}

  long start(long j) const override { return j <= m_ ? 0 : (j - m_) * h_; }
  long end(long j) const override { return (j + 1) * h_; }
  double value(int r, long k, long j) const override {
    const auto& t = (*tables_)[std::min<long>(j, m_)][r];  // interior columns share column m's
    const long i = k - start(j);
    return i >= 0 && i < static_cast<long>(t.size()) ? t[i] : 0.0;
  }
  /// The interior columns share column m's table: sum_j t[k - start(j)] p_j with direct
  /// indexing (the value() calls were a third of a stream's end flush: 1.45 M of 4.4 M
  /// instructions on the seed stream, 0.67 M now).
  double combine(int r, long k, long first, long last, const double* p) const override {
    double u = 0;
    long j = first;
    for (; j < last && j < m_; ++j) {  // the clamped start columns
      const std::vector<double>& t = (*tables_)[j][r];
      if (k < static_cast<long>(t.size())) u += t[k] * p[j - first];
    }
    if (j == last) return u;
    const std::vector<double>& t = (*tables_)[m_][r];
    const long size = static_cast<long>(t.size());
    for (long i = k - (j - m_) * h_; j < last; ++j, i -= h_)
      if (i >= 0 && i < size) u += t[i] * p[j - first];
    return u;
  }
  long shape(long j) const override { return j >= m_ ? h_ : 0; }
  int degree() const override { return m_; }
  long first_column(long k) const override { return k / h_; }
  /// Columns for samples 0..count-1, less one that would start in the very last span (it
  /// would touch only a few samples and leave the last window's problem singular).
  long columns_for(long count) const { return std::max<long>(m_ + 1, (count - 1) / h_ + m_); }

 private:
  static ColumnTables build(int m, long h, double ts) {
    const auto start = [h, m](long j) { return j <= m ? 0 : (j - m) * h; };
    const auto end = [h](long j) { return (j + 1) * h; };
    // Knots in sample units: m+1 zeros, then h, 2h, ...; long enough that the first m+1
    // columns (m clamped ones and the first interior one) are unaffected by its far end.
    const int spans = 2 * m + 3;
    Spline s;
    s.degree = m;
    s.knots.assign(m + 1, 0.0);
    for (int i = 1; i < spans; ++i) s.knots.push_back(static_cast<double>(i * h));
    s.knots.insert(s.knots.end(), m + 1, spans * static_cast<double>(h));
    ColumnTables tables(m + 1, std::vector<std::vector<double>>(kMaxOrder + 1));
    for (int j = 0; j <= m; ++j)
      for (auto& t : tables[j]) t.assign(end(j) - start(j), 0.0);
    for (long k = 0; k < (2 * m + 1) * h; ++k) {
      const BasisPoint bp = evaluate_basis(s, static_cast<double>(k), kMaxOrder);
      for (int i = 0; i <= m; ++i) {
        const int j = bp.first + i;
        if (j > m || k < start(j) || k >= end(j)) continue;
        for (int r = 0; r <= kMaxOrder; ++r)  // d/dt = (1/Ts) d/dk
          tables[j][r][k - start(j)] = bp.ders(r, i) / std::pow(ts, r);
      }
    }
    return tables;
  }

  /// The tables depend on (degree, h, Ts) only: the last few (small ones) are kept, so that a
  /// stream opening with the settings of a recent one skips their evaluation (~60 % of a
  /// compensator's construction, ~2.9 M instructions at degree 5, h = 100).
  static std::shared_ptr<const ColumnTables> shared(int m, long h, double ts) {
    using Key = std::tuple<int, long, double>;
    static std::mutex mutex;
    static std::deque<std::pair<Key, std::shared_ptr<const ColumnTables>>> recent;
    constexpr std::size_t kKept = 4;
    constexpr long kMaxKeptValues = 1L << 17;  // 1 MB of doubles
    const Key key{m, h, ts};
    {
      const std::lock_guard lock(mutex);
      for (const auto& [k, tables] : recent)
        if (k == key) return tables;
    }
    auto tables = std::make_shared<const ColumnTables>(build(m, h, ts));
    if (static_cast<long>(m + 1) * (kMaxOrder + 1) * (m + 1) * h <= kMaxKeptValues) {
      const std::lock_guard lock(mutex);
      recent.emplace_front(key, tables);
      if (recent.size() > kKept) recent.pop_back();
    }
    return tables;
  }

  int m_;
  long h_;
  std::shared_ptr<const ColumnTables> tables_;
};

void validate_stream(const PlantModel& plant, const StreamSettings& s) {
  try {
    validate(plant);
  } catch (const InvalidInput& e) {
    throw e.at("plant.model");
  }
  if (!(std::isfinite(s.sample_time_s) && s.sample_time_s > 0))
    throw InvalidInput("sample_time_s", "must be a finite number > 0 s");
  if (s.degree < 1 || s.degree > 9) throw InvalidInput("degree", "must be from 1 to 9");
  if (s.knot_spacing_samples < 1) throw InvalidInput("knot_spacing_samples", "must be >= 1");
  const long support = static_cast<long>(s.degree + 1) * s.knot_spacing_samples;
  if (s.window_samples < support + 1)
    throw InvalidInput("window_samples", "must cover one basis function support (" +
                                             std::to_string(support + 1) + " samples)");
  if (s.commit_samples < 1 || s.commit_samples > s.window_samples)
    throw InvalidInput("commit_samples", "must be from 1 to window_samples");
  if (s.initial_derivatives < -1 || s.initial_derivatives > std::min(3, s.degree - 1))
    throw InvalidInput("initial_derivatives", "must be from -1 to min(3, degree - 1)");
  if (!(std::isfinite(s.history_s) && s.history_s >= 0 && s.history_s <= 3600))
    throw InvalidInput("history_s", "must be a number from 0 to 3600 s");
}

LinearSystem validated_plant(const PlantModel& plant, double sample_time_s) {
  try {
    validate(plant);
  } catch (const InvalidInput& e) {
    throw e.at("plant.model");
  }
  return discretize_zoh(to_state_space(plant), sample_time_s);
}

}  // namespace

// The first windows of a stream have layouts no earlier window built; a few ahead suffice to
// reach the layout that repeats for the rest of the stream.
constexpr int kWindowsAhead = 4;
// Coefficients the command history may hold beyond what it needs: it is compacted (in place)
// when half of this is stale, and one push commits at most a few windows' worth.
constexpr long kHistorySlack = 1024;

struct StreamingCompensator::Impl {
  StreamSettings settings;
  LinearSystem plant;
  UniformColumns columns;
  std::vector<WindowSignal> signals;
  std::unique_ptr<detail::WindowEngine> engine;
  std::vector<double> head;  // first samples, until the initial conditions are known
  double u0 = 0;
  long emitted = 0;
  std::string message;
  WindowedResult result;

  Impl(const PlantModel& model, const StreamSettings& s)
      : settings(s),
        plant(discretize_zoh(to_state_space(model), s.sample_time_s)),
        columns(s.degree, s.knot_spacing_samples, s.sample_time_s) {
    // Room for the whole history once: recording it then allocates nothing.
    if (history_samples > 0)
      history.reserve(static_cast<std::size_t>(history_samples / s.knot_spacing_samples +
                                               2 * (s.degree + 1) + kHistorySlack));
    signals.push_back({0, 1.0, std::nullopt});
    for (int r = 1; r <= 3; ++r)
      if (s.limits.output.by_order[r - 1])
        signals.push_back({r, 0.0, s.limits.output.by_order[r - 1]});
  }

  /// The engine starts once the first samples fix x_d(0) and its derivatives (Eq. 11).
  void start(const std::vector<double>& x) {
    const double ts = settings.sample_time_s;
    const auto at = [&](std::size_t k) { return x[std::min(k, x.size() - 1)]; };
    u0 = x[0];
    Eigen::VectorXd z(settings.initial_derivatives + 1);
    if (z.size() > 0) z(0) = 0.0;  // deviation form
    if (z.size() > 1) z(1) = (-3 * at(0) + 4 * at(1) - at(2)) / (2 * ts);
    if (z.size() > 2) z(2) = (2 * at(0) - 5 * at(1) + 4 * at(2) - at(3)) / (ts * ts);
    if (z.size() > 3)
      z(3) = (-5 * at(0) + 18 * at(1) - 24 * at(2) + 14 * at(3) - 3 * at(4)) / (2 * ts * ts * ts);
    initial = z;
    engine = make_engine();
  }

  std::unique_ptr<detail::WindowEngine> make_engine() const {
    return detail::make_window_engine(
        plant, columns, std::numeric_limits<long>::max() / 4, signals, initial,
        settings.limits.command,
        {settings.window_samples, settings.commit_samples, settings.warm_start},
        settings.sample_time_s, {});
  }

  Eigen::VectorXd initial;  // Q p = z right-hand side (Eq. 11)
  const long history_samples = std::lround(settings.history_s / settings.sample_time_s);

  // The committed coefficients of columns [history_base, history_base + size) covering the
  // last history_samples committed samples: what update_plant() simulates the new plant over.
  std::vector<double> history;
  long history_base = 0;
  int revision = 0;
  std::deque<std::pair<long, int>> revisions;  // (first sample, revision), oldest first

  void record_history() {
    const long H = history_samples;
    if (H == 0 || !engine) return;
    for (long j = history_base + static_cast<long>(history.size()); j < engine->committed(); ++j)
      history.push_back(engine->coefficient(j));
    // Columns still active at the oldest sample kept; dropped in large steps, in place.
    const long oldest = std::max(0L, columns.start(engine->committed()) - H);
    const long drop = std::min(columns.first_column(oldest), engine->committed()) - history_base;
    if (drop > kHistorySlack / 2) {
      history.erase(history.begin(), history.begin() + drop);
      history_base += drop;
    }
  }

  /// The new plant's states at sample k0 (one per signal, deviation form) from the committed
  /// command over [k0 - history_samples, k0). Before that window the plant is taken in
  /// equilibrium with the command there: with a stable plant the error this leaves decays
  /// like the plant's free response over the history (the seed X axis' slowest mode, 42.6 Hz
  /// at zeta 0.007, to 0.35 % of it over 3 s).
  std::vector<Eigen::VectorXd> rebuilt_states(const LinearSystem& g, long k0,
                                              long committed) const {
    const int m = settings.degree;
    const long from = std::max(
        {0L, k0 - history_samples, history_base > 0 ? columns.start(history_base + m) : 0L});
    std::vector<Eigen::VectorXd> states;
    const Eigen::VectorXd equilibrium =
        from == 0 ? Eigen::VectorXd::Zero(g.order())
                  : Eigen::VectorXd((Eigen::MatrixXd::Identity(g.order(), g.order()) - g.A)
                                        .partialPivLu()
                                        .solve(g.B));
    for (const WindowSignal& signal : signals) {
      const auto u = [&](long k) {
        const long first = columns.first_column(k);
        const long last = std::min<long>(first + m + 1, committed);
        return first < last ? columns.combine(signal.order, k, first, last,
                                              history.data() + (first - history_base))
                            : 0.0;
      };
      Eigen::VectorXd x =
          from < k0 ? Eigen::VectorXd(equilibrium * u(from)) : Eigen::VectorXd::Zero(g.order());
      for (long k = from; k < k0; ++k) x = g.A * x + g.B * u(k);
      states.push_back(std::move(x));
    }
    return states;
  }

  double last_desired = 0;

  // Reused for every push: once their capacity fits the push size, feeding allocates nothing.
  std::vector<double> deviation, zeros;
  std::vector<const double*> per_signal;

  void feed(std::span<const double> desired) {
    if (!desired.empty()) last_desired = desired.back();
    deviation.resize(desired.size());
    zeros.assign(desired.size(), 0.0);
    for (std::size_t i = 0; i < desired.size(); ++i) deviation[i] = desired[i] - u0;
    per_signal.assign(signals.size(), zeros.data());
    per_signal[0] = deviation.data();
    engine->append(per_signal, static_cast<long>(desired.size()));
  }

  // A window that failed in work_ahead(): reported by the next push or finish.
  SolverStatus failed = SolverStatus::kOptimal;

  SolverStatus fail() {
    message = result.message;
    failed = result.status;
    return failed;
  }

  /// Runs the windows the samples now due need (all of them once the stream has ended).
  SolverStatus run(std::vector<double>& command, long due, bool all = false) {
    if (failed != SolverStatus::kOptimal) return failed;
    if (!(all ? engine->run_available(result) : engine->run_until(due, result))) return fail();
    due = std::min(due, engine->final_samples());
    for (; emitted < due; ++emitted) command.push_back(u0 + engine->command(0, emitted));
    record_history();  // before the engine releases coefficients
    engine->release_before(emitted);
    return SolverStatus::kOptimal;
  }
};

StreamingCompensator::StreamingCompensator(const PlantModel& plant, const StreamSettings& s) {
  validate_stream(plant, s);
  impl_ = std::make_unique<Impl>(plant, s);
}
StreamingCompensator::~StreamingCompensator() = default;
StreamingCompensator::StreamingCompensator(StreamingCompensator&&) noexcept = default;
StreamingCompensator& StreamingCompensator::operator=(StreamingCompensator&&) noexcept = default;

SolverStatus StreamingCompensator::push(std::span<const double> desired,
                                        std::vector<double>& command) {
  Impl& s = *impl_;
  if (!s.engine) {
    s.head.insert(s.head.end(), desired.begin(), desired.end());
    if (s.head.size() < 5) return SolverStatus::kOptimal;
    s.start(s.head);
    desired = s.head;
  }
  s.feed(desired);
  s.head.clear();
  return s.run(command, s.engine->received() - s.settings.window_samples);
}

SolverStatus StreamingCompensator::finish(std::vector<double>& command) {
  Impl& s = *impl_;
  if (!s.engine) {
    if (s.head.empty()) return SolverStatus::kOptimal;
    s.start(s.head);
    s.feed(s.head);
    s.head.clear();
  }
  // Hold the last value for one basis support so that the last columns, which barely touch
  // the final samples, are still well determined; only the real samples are emitted.
  const long received = s.engine->received();
  std::vector<double> hold(
      static_cast<std::size_t>((s.settings.degree + 1) * s.settings.knot_spacing_samples),
      s.last_desired);
  s.feed(hold);
  s.engine->finish(s.columns.columns_for(s.engine->received()));
  return s.run(command, received, true);
}

bool StreamingCompensator::work_ahead(bool build) {
  Impl& s = *impl_;
  if (!s.engine || s.failed != SolverStatus::kOptimal) return false;
  bool ran = false;
  if (!s.engine->run_one_ready(s.result, ran)) {
    s.fail();
    return false;
  }
  return ran || (build && s.engine->prebuild(kWindowsAhead));
}

bool StreamingCompensator::has_work_ahead(bool build) {
  Impl& s = *impl_;
  if (!s.engine || s.failed != SolverStatus::kOptimal) return false;
  return s.engine->window_ready() || (build && s.engine->prebuild_pending(kWindowsAhead));
}

long StreamingCompensator::update_plant(const PlantModel& model) {
  Impl& s = *impl_;
  if (s.history_samples == 0)
    throw InvalidInput("history_s",
                       "is 0: the stream keeps no command history to rebuild the plant state "
                       "from (set it > 0 before the stream starts)");
  LinearSystem g = validated_plant(model, s.settings.sample_time_s);
  long first = 0;
  if (s.engine && s.failed == SolverStatus::kOptimal) {
    s.record_history();
    const long k0 = s.engine->window_start(), committed = s.engine->committed();
    std::vector<Eigen::VectorXd> states = s.rebuilt_states(g, k0, committed);
    s.plant = std::move(g);
    std::unique_ptr<detail::WindowEngine> engine = s.make_engine();
    engine->resume(s.engine->take_position(), states);
    s.engine = std::move(engine);
    first = k0;
  } else {
    s.plant = std::move(g);  // the engine starts with it (or has failed for good)
    first = s.engine ? s.engine->window_start() : 0;
  }
  ++s.revision;
  s.revisions.emplace_back(first, s.revision);
  if (s.revisions.size() > 64) s.revisions.pop_front();
  return first;
}

int StreamingCompensator::model_revision() const {
  return impl_->revision;
}

int StreamingCompensator::revision_of(long sample) const {
  const auto& r = impl_->revisions;
  for (auto it = r.rbegin(); it != r.rend(); ++it)
    if (it->first <= sample) return it->second;
  return r.empty() ? 0 : r.front().second - 1;
}

long StreamingCompensator::delay_samples() const {
  return impl_->settings.window_samples;
}
long StreamingCompensator::received_samples() const {
  return impl_->engine ? impl_->engine->received() : static_cast<long>(impl_->head.size());
}
long StreamingCompensator::emitted_samples() const {
  return impl_->emitted;
}
const std::string& StreamingCompensator::message() const {
  return impl_->message;
}
std::size_t StreamingCompensator::retained_values() const {
  return impl_->history.size() +
         (impl_->engine ? impl_->engine->retained_values() : impl_->head.size());
}

}  // namespace quell
