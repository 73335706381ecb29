// The limited look-ahead window loop (internal). Each window solves the free coefficients
// against the targets minus the effect of everything already committed (carried plant states
// and the committed columns that still overlap the window), then commits the columns whose
// support ends in the first B samples. Committed coefficients never change, so the command is
// one C^(m-1) spline. Interior windows of a uniform integer knot spacing have identical
// layouts: their filtered basis and normal matrix are computed once and reused.
#pragma once

#include <algorithm>
#include <array>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "band_search.hpp"
#include "fixed_order.hpp"
#include "quell/least_squares.hpp"
#include "quell/lookahead.hpp"
#include "window_plan.hpp"

namespace quell::detail {

/// Column layout of a window relative to its first sample: the reuse key.
struct Layout {
  long length = 0;
  bool first = false;  // carries the initial conditions
  bool last = false;   // reaches the end of the trajectory
  long commit = 0;     // columns committed after the window
  std::vector<long> free_shape, free_offset, known_shape, known_offset;
  bool cacheable = true;
  bool operator<(const Layout& o) const {
    return std::tie(length, first, last, commit, free_shape, free_offset, known_shape,
                    known_offset) < std::tie(o.length, o.first, o.last, o.commit, o.free_shape,
                                             o.free_offset, o.known_shape, o.known_offset);
  }
};

/// Command-limit rows of one window: sample k's row has at most degree + 1 non-zeros, at
/// free columns first[k] .. first[k] + width - 1 (entries of columns that are not free are 0).
/// Consecutive samples of one knot span share `first`: a group (band_search.hpp).
struct BandRows {
  Eigen::MatrixXd values;  // len x width
  std::vector<long> first;
  std::vector<BandGroup> groups;
  Eigen::MatrixXd group_bound;  // width x groups: max |values(k, i)| over the group's samples
};

/// Everything about a window that does not depend on the coefficients or carried states.
struct CachedWindow {
  std::vector<Eigen::MatrixXd> filtered;        // per signal: len x free, from rest at k0
  NormalEquations ne;                           // H only; b is per window
  std::unique_ptr<ScaledCholesky> factor;       // of H, shared by every window of the layout
  Eigen::MatrixXd free_response;                // len x nx: output of a state at k0 (C A^i)
  std::vector<Eigen::MatrixXd> known_response;  // per signal: len x known, from rest at k0
  Eigen::MatrixXd advance_state;                // A^(k0_next - k0)
  std::vector<Eigen::MatrixXd> advance_input;   // per signal: nx x (known + committed)
  std::vector<int> limit_orders;                // command-limited orders r
  std::vector<BandRows> limit_free;             // per limited order: N_r on len x free
  std::vector<Eigen::MatrixXd> limit_known;     // per limited order: N_r on len x known
};

/// Limits over one window's samples, on the free coefficients, with the known part as offset.
/// Refers to the window's matrices (nothing is copied); command rows are banded, so checking
/// every sample costs O(len * degree) instead of O(len * free).
class WindowLimits : public ConstraintOracle {
 public:
  static constexpr std::size_t kMaxRows = 6;  // command and output, velocity/accel./jerk
  WindowLimits() = default;
  struct Row {
    const char* name = nullptr;  // "limits.command.velocity"
    double limit = 0;
    const BandRows* band = nullptr;           // command limits
    const Eigen::MatrixXd* dense = nullptr;   // output limits: len x free
    const Eigen::VectorXd* offset = nullptr;  // len
  };

  void reset(long k0, long len, double ts) {
    k0_ = k0, len_ = len, ts_ = ts, count_ = 0;
    bands_.clear();
  }
  void add(const Row& row) {
    if (row.band) {  // no group evaluated yet in this window
      const BandRows& b = *row.band;
      band_row_[bands_.add({b.values.data(), b.values.rows(), false, b.values.cols(), &b.groups,
                            &b.group_bound, row.offset->data(), row.limit})] = count_;
    }
    rows_[count_++] = row;
  }
  std::size_t size() const { return count_; }

  long id(std::size_t l, bool upper, long k) const {
    return (static_cast<long>(l) * 2 + (upper ? 0 : 1)) * len_ + k;
  }
  std::size_t limit_of(long id) const { return static_cast<std::size_t>(id / len_ / 2); }
  bool upper_of(long id) const { return (id / len_) % 2 == 0; }
  long sample_of(long id) const { return id % len_; }  // relative to the window start

  long most_violated(const Eigen::VectorXd& pf, double tol) override {
    long worst_id = -1;
    double worst = tol;
    value_.resize(len_);
    for (std::size_t l = 0; l < count_; ++l) {
      const Row& r = rows_[l];
      if (r.band) continue;
      value_.noalias() = *r.dense * pf;
      value_ += *r.offset;
      // One bound per limit: the most violated sample is the largest |value|.
      Eigen::Index k = 0;
      const double peak = value_.cwiseAbs().maxCoeff(&k);
      const double excess = (peak - r.limit) / r.limit;
      if (excess > worst) worst = excess, worst_id = id(l, value_(k) > 0, k);
    }
    // Banded limits: only the knot-span groups that may hold the maximum are evaluated.
    BandedLimitSearch::Hit hit;
    if (bands_.search(pf.data(), worst, hit))
      worst_id = id(band_row_[hit.band], hit.upper, hit.row);
    return worst_id;
  }

  void constraint_into(long id, Eigen::VectorXd& a, double& c) override {
    const Row& r = rows_[limit_of(id)];
    const long k = sample_of(id);
    if (r.band) {
      a.setZero();
      a.segment(r.band->first[k], r.band->values.cols()) = r.band->values.row(k).transpose();
    } else {
      a = r.dense->row(k).transpose();
    }
    // upper: -(a p + o) >= -L; lower: a p + o >= -L.
    if (upper_of(id)) {
      a = -a;
      c = -r.limit + (*r.offset)(k);
    } else {
      c = -r.limit - (*r.offset)(k);
    }
  }
  LinearConstraint constraint(long id) override {
    const Row& r = rows_[limit_of(id)];
    LinearConstraint out;
    out.a.resize(r.band ? static_cast<Eigen::Index>(free_) : r.dense->cols());
    constraint_into(id, out.a, out.c);
    return out;
  }
  void set_free(long free) { free_ = free; }
  std::string describe(long id) const override {
    const Row& r = rows_[limit_of(id)];
    const long k = sample_of(id) + k0_;
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s (%g) at t = %.6g s (sample %ld)", r.name, r.limit, k * ts_,
                  k);
    return buf;
  }

 private:
  std::array<Row, kMaxRows> rows_{};
  BandedLimitSearch bands_;
  std::array<std::size_t, kMaxRows> band_row_{};  // the row of each band
  std::size_t count_ = 0;
  long k0_ = 0, len_ = 1, free_ = 0;
  double ts_ = 0;
  Eigen::VectorXd value_;
};

/// Where an engine stands between two windows: all a new engine (another plant) needs to go
/// on from there, except the carried plant states, which depend on the plant.
struct EnginePosition {
  std::vector<std::vector<double>> buffer;  // targets per signal, from buffer_base
  long buffer_base = 0, received = 0, end = std::numeric_limits<long>::max();
  std::vector<double> p;  // coefficients (committed and stale free ones), from p_base
  long p_base = 0, columns = 0, committed = 0, k0 = 0;
};

/// The window loop behind both the batch solver and the streaming compensator.
class WindowEngine {
 public:
  virtual ~WindowEngine() = default;
  virtual void append(const std::vector<const double*>& samples, long count) = 0;
  /// No more samples; the spline has `columns` columns in all.
  virtual void finish(long columns) = 0;
  virtual bool run_available(WindowedResult& out) = 0;
  /// Runs the windows that commit samples before `samples` (as far as the data allows).
  virtual bool run_until(long samples, WindowedResult& out) = 0;
  /// Runs one window whose samples have all arrived; false when there is none.
  virtual bool run_one_ready(WindowedResult& out, bool& ran) = 0;
  /// Whether run_one_ready() would solve a window.
  virtual bool window_ready() const = 0;
  /// Builds the matrices of one of the next `windows` windows that no window built yet (the
  /// first ones of a stream, cold); false when they are all built. Changes no result.
  virtual bool prebuild(int windows) = 0;
  /// Whether prebuild(windows) would build one (cheap: it finds the window but builds nothing).
  virtual bool prebuild_pending(int windows) = 0;
  virtual long final_samples() const = 0;
  virtual long received() const = 0;
  virtual double command(int order, long k) const = 0;
  virtual double coefficient(long j) const = 0;
  virtual void release_before(long k) = 0;
  /// Targets and coefficients held: bounded for a stream that releases what it emitted.
  virtual std::size_t retained_values() const = 0;
  /// Columns committed so far; the next window starts at sample window_start().
  virtual long committed() const = 0;
  virtual long window_start() const = 0;
  /// The stream position, moved out (the engine is not used afterwards).
  virtual EnginePosition take_position() = 0;
  /// Goes on from `position` (of an engine of another plant) with these plant states at its
  /// window start, one per signal. Only for an engine that has run no window.
  virtual void resume(EnginePosition position, const std::vector<Eigen::VectorXd>& states) = 0;
};

template <int N>
class WindowSolver : public WindowEngine {
 public:
  using Vec = typename detail::Fixed<N>::Vec;

  /// `columns` is the column count when known (batch), or a bound never reached (stream).
  WindowSolver(const LinearSystem& g, const ColumnSource& cols, long columns,
               std::vector<WindowSignal> signals, Eigen::VectorXd initial,
               DerivativeLimits command_limits, WindowSettings settings, double ts,
               std::function<bool(double)> progress)
      : g_(g),
        A_(g.A),
        B_(g.B),
        C_(g.C),
        cols_(cols),
        n_(columns),
        signals_(std::move(signals)),
        initial_(std::move(initial)),
        command_limits_(command_limits),
        settings_(settings),
        ts_(ts),
        progress_(std::move(progress)),
        degree_plus_1_(cols.degree() + 1),
        buffer_(signals_.size()),
        state_(signals_.size(), Eigen::VectorXd::Zero(g.order())),
        offsets_(signals_.size()) {
    active_.reserve(256);
    warm_.reserve(256);
  }

  /// Appends target samples (one pointer per signal, deviation form).
  void append(const std::vector<const double*>& samples, long count) override {
    for (std::size_t s = 0; s < signals_.size(); ++s)
      buffer_[s].insert(buffer_[s].end(), samples[s], samples[s] + count);
    received_ += count;
  }

  void finish(long columns) override {
    end_ = received_;
    n_ = columns;
  }

  long final_samples() const override { return k0_; }
  long received() const override { return received_; }

  /// d^r/dt^r of the committed command at sample k < final_samples() (deviation form).
  double command(int order, long k) const override {
    const long first = cols_.first_column(k);
    const long last = std::min(n_, first + degree_plus_1_);
    return first < last ? cols_.combine(order, k, first, last, p_.data() + (first - p_base_)) : 0;
  }

  double coefficient(long j) const override { return p_[j - p_base_]; }

  /// Forgets targets before the current window and coefficients no longer active at `k`.
  void release_before(long k) override {
    const long keep_from = std::min(k0_, k);
    const long drop = keep_from - buffer_base_;
    if (drop > settings_.window_samples) {  // amortized: compact in large steps, in place
      for (auto& b : buffer_) b.erase(b.begin(), b.begin() + drop);
      buffer_base_ += drop;
    }
    const long at = std::max(0L, std::min({k, k0_, received_ - 1}));
    const long first = std::min(cols_.first_column(at), committed_) - degree_plus_1_;
    const long pdrop = first - p_base_;
    if (pdrop > 256) {
      p_.erase(p_.begin(), p_.begin() + pdrop);
      p_base_ += pdrop;
    }
  }

  long committed() const override { return committed_; }
  long window_start() const override { return k0_; }

  EnginePosition take_position() override {
    return {std::move(buffer_), buffer_base_, received_, end_, std::move(p_), p_base_, n_,
            committed_,         k0_};
  }

  void resume(EnginePosition position, const std::vector<Eigen::VectorXd>& states) override {
    buffer_ = std::move(position.buffer);
    buffer_base_ = position.buffer_base, received_ = position.received, end_ = position.end;
    p_ = std::move(position.p);
    p_base_ = position.p_base, n_ = position.columns;
    committed_ = position.committed, k0_ = position.k0;
    for (std::size_t s = 0; s < state_.size(); ++s) state_[s] = states[s];
  }

  std::size_t retained_values() const override {
    std::size_t n = p_.size();
    for (const auto& b : buffer_) n += static_cast<std::size_t>(b.size());
    return n;
  }

  /// Runs every window the samples so far allow; false on a solver failure.
  bool run_available(WindowedResult& out) override {
    return run_until(std::numeric_limits<long>::max(), out);
  }

  bool run_until(long samples, WindowedResult& out) override {
    while (committed_ < n_ && k0_ < samples) {
      const long R = end_;  // LONG_MAX while the stream goes on
      if (k0_ + settings_.window_samples > received_ && received_ < R) return true;
      if (progress_ && R < std::numeric_limits<long>::max() &&
          !progress_(static_cast<double>(k0_) / R)) {
        out.status = SolverStatus::kCancelled;
        out.message = "cancelled";
        return false;
      }
      if (!window(out)) return false;
    }
    return true;
  }

  bool run_one_ready(WindowedResult& out, bool& ran) override {
    ran = window_ready();
    return !ran || window(out);
  }

  bool window_ready() const override {
    return committed_ < n_ && (k0_ + settings_.window_samples <= received_ || received_ >= end_);
  }

  bool prebuild(int windows) override {
    const std::optional<Plan> plan = unbuilt_plan(windows);
    if (!plan) return false;
    CachedWindow w = build_window(plan->k0, plan->k1, plan->committed, plan->c1, plan->kc0,
                                  plan->next, plan->k0_next);
    if (plan_layout_.cacheable)
      cache_.emplace(plan_layout_, std::move(w));
    else
      prebuilt_.emplace(plan->k0, Prebuilt{*plan, std::move(w)});
    return true;
  }

  bool prebuild_pending(int windows) override { return unbuilt_plan(windows).has_value(); }

 private:
  using Plan = WindowPlan;
  struct Prebuilt {
    Plan plan;
    CachedWindow window;
  };

  /// The first of the next `windows` windows that no window built yet (its layout left in
  /// plan_layout_); none when they are all built or the last window comes first.
  std::optional<Plan> unbuilt_plan(int windows) {
    // Asked between every two segments of a stream, and after the first windows the answer is
    // none for good at a given position: builds only add layouts, so a position (everything
    // next_plan reads) that had none has none until it moves.
    const std::array<long, 6> at{k0_, committed_, n_, end_, p_base_, windows};
    if (at == none_unbuilt_at_) return std::nullopt;
    Plan plan{k0_, committed_};
    for (int i = 0; i < windows && plan.committed < n_; ++i) {
      plan = next_plan(plan.k0, plan.committed);
      if (plan.k1 == end_) return std::nullopt;  // the last window: built when it runs
      Layout& layout = plan_layout_;
      make_layout(layout, plan.k0, plan.k1, plan.committed, plan.c1, plan.kc0);
      layout.last = false;
      layout.commit = plan.next - plan.committed;
      if (layout.cacheable ? cache_.count(layout) == 0 : prebuilt_.count(plan.k0) == 0) return plan;
      plan = {plan.k0_next, plan.next};
    }
    none_unbuilt_at_ = at;
    return std::nullopt;
  }

  Plan next_plan(long k0, long committed) const {
    return plan_window(cols_, n_, end_, p_base_, settings_, k0, committed);
  }

  bool window(WindowedResult& out) {
    const long R = end_;
    const Plan plan = next_plan(k0_, committed_);
    const long k0 = plan.k0, committed = plan.committed, k1 = plan.k1, c1 = plan.c1, kc0 = plan.kc0,
               next = plan.next, k0_next = plan.k0_next;

    Layout& layout = layout_;  // reused: steady-state windows allocate nothing
    make_layout(layout, k0, k1, committed, c1, kc0);
    layout.last = k1 == R;
    layout.commit = next - committed;
    const CachedWindow* win = nullptr;
    CachedWindow fresh;
    auto it = layout.cacheable ? cache_.find(layout) : cache_.end();
    if (it != cache_.end()) {
      win = &it->second;
      ++out.stats.cached_windows;
    } else if (auto pre = layout.cacheable ? prebuilt_.end() : prebuilt_.find(k0);
               pre != prebuilt_.end() && pre->second.plan == plan) {
      fresh = std::move(pre->second.window);  // built ahead for this very window
      win = &fresh;
    } else {
      fresh = build_window(k0, k1, committed, c1, kc0, next, k0_next);
      win = layout.cacheable ? &cache_.emplace(layout, std::move(fresh)).first->second : &fresh;
    }
    ++out.stats.windows;
    if (!prebuilt_.empty()) prebuilt_.erase(prebuilt_.begin(), prebuilt_.upper_bound(k0));

    // Effect of the past on this window: carried states plus the overlapping known columns.
    const long len = k1 - k0, nf = c1 - committed;
    if (static_cast<long>(p_.size()) < c1 - p_base_) p_.resize(c1 - p_base_, 0.0);
    const Eigen::Map<const Eigen::VectorXd> known(p_.data() + (kc0 - p_base_), committed - kc0);
    b_.resize(nf);
    b_.setZero();
    for (std::size_t s = 0; s < signals_.size(); ++s) {
      Eigen::VectorXd& offset = offsets_[s];
      offset.resize(len);
      offset.noalias() = win->free_response * state_[s];
      offset.noalias() += win->known_response[s] * known;
      if (signals_[s].weight == 0) continue;
      residual_.resize(len);
      residual_ =
          Eigen::Map<const Eigen::VectorXd>(buffer_[s].data() + (k0 - buffer_base_), len) - offset;
      bs_.resize(nf);
      bs_.noalias() = win->filtered[s].transpose() * residual_;
      b_ += signals_[s].weight * signals_[s].weight * bs_;
    }
    const EqualityConstraints eq = initial_conditions(k0, committed, c1);
    if (!solve(eq, *win, k0, len, nf, known, out)) return false;
    Eigen::Map<Eigen::VectorXd>(p_.data() + (committed - p_base_), nf) = pf_;
    const Eigen::Map<const Eigen::VectorXd> settled(p_.data() + (kc0 - p_base_), next - kc0);
    for (std::size_t s = 0; s < signals_.size(); ++s) {
      state_next_.resize(g_.order());
      state_next_.noalias() = win->advance_state * state_[s];
      state_next_.noalias() += win->advance_input[s] * settled;
      state_[s].swap(state_next_);
    }
    committed_ = next;
    k0_ = k0_next;
    return true;
  }

  void make_layout(Layout& l, long k0, long k1, long c0, long c1, long kc0) const {
    l.free_shape.clear(), l.free_offset.clear(), l.known_shape.clear(), l.known_offset.clear();
    l.cacheable = true;
    l.length = k1 - k0;
    l.first = k0 == 0;
    for (long j = c0; j < c1; ++j) {
      l.free_shape.push_back(cols_.shape(j));
      l.free_offset.push_back(cols_.start(j) - k0);
      l.cacheable = l.cacheable && cols_.shape(j) != 0;
    }
    for (long j = kc0; j < c0; ++j) {
      l.known_shape.push_back(cols_.shape(j));
      l.known_offset.push_back(cols_.start(j) - k0);
      l.cacheable = l.cacheable && cols_.shape(j) != 0;
    }
  }

  /// Initial conditions bind the columns active at t = 0 that are still free, less what the
  /// committed ones already contribute; rows with no free column left are settled.
  EqualityConstraints initial_conditions(long k0, long c0, long c1) const {
    EqualityConstraints eq;
    if (k0 != 0) return eq;
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<double> rhs;
    for (Eigen::Index r = 0; r < initial_.size(); ++r) {
      const int order = static_cast<int>(r);
      Eigen::RowVectorXd q(c1 - c0);
      for (long j = c0; j < c1; ++j) q(j - c0) = cols_.value(order, 0, j);
      double known = 0;
      for (long j = p_base_; j < c0; ++j) known += cols_.value(order, 0, j) * coefficient(j);
      if (q.cwiseAbs().maxCoeff() == 0) continue;
      rows.push_back(q);
      rhs.push_back(initial_(r) - known);
    }
    eq.Q.resize(static_cast<Eigen::Index>(rows.size()), c1 - c0);
    eq.z.resize(static_cast<Eigen::Index>(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) eq.Q.row(i) = rows[i], eq.z(i) = rhs[i];
    return eq;
  }

  /// Response over [k0, k1) to column j's order-r values from rest at k0 (its values before
  /// k0 are already in the carried state).
  Eigen::VectorXd column_response(int order, long j, long k0, long k1) const {
    Eigen::VectorXd y = Eigen::VectorXd::Zero(k1 - k0);
    Vec s = Vec::Zero(g_.order());
    const long end = std::min(cols_.end(j), k1);
    for (long k = std::max(cols_.start(j), k0); k < k1; ++k) {
      const double u = k < end ? cols_.value(order, k, j) : 0.0;
      y(k - k0) = C_.dot(s) + g_.D * u;
      s = A_ * s + B_ * u;
    }
    return y;
  }

  /// State at k0_next left by column j's order-r values on [k0, k0_next), from rest at k0.
  Vec column_state(int order, long j, long k0, long k0_next) const {
    Vec s = Vec::Zero(g_.order());
    for (long k = std::max(cols_.start(j), k0); k < k0_next; ++k)
      s = A_ * s + B_ * (k < cols_.end(j) ? cols_.value(order, k, j) : 0.0);
    return s;
  }

  /// column_response through a memo per (order, shape, samples started before k0): columns
  /// of one shape id are exact shifts of each other, so their responses from rest at k0 are
  /// the same numbers (the same arithmetic) shifted by where they start, and a window's build
  /// copies them instead of running the plant once per column.
  void response_into(int order, long j, long k0, long k1, Eigen::Ref<Eigen::VectorXd> y) {
    const long len = k1 - k0, shape = cols_.shape(j), offset = cols_.start(j) - k0;
    const long W = settings_.window_samples;
    if (shape == 0 || len > W || cols_.end(j) - cols_.start(j) >= W) {
      y = column_response(order, j, k0, k1);
      return;
    }
    const long from = std::max(cols_.start(j), k0), lead = std::min(from - k0, len);
    auto [memo, fresh] = responses_.try_emplace({order, shape, std::min(offset, 0L)});
    if (fresh) memo->second = column_response(order, j, from, from + W);
    y.head(lead).setZero();
    y.tail(len - lead) = memo->second.head(len - lead);
  }

  /// The lower triangle of H += w2 F^T F. The columns of F are causal responses, zero above
  /// the row where their column starts: a block of rows touches only the columns that have
  /// started by its end, a prefix once the leading zeros are made non-decreasing. On a
  /// stream's last window (built while the controller waits) 0.71 M instructions against the
  /// dense product's 1.7 M (callgrind, seed stream).
  static void add_causal_gram(const Eigen::MatrixXd& F, double w2, Eigen::MatrixXd& H) {
    const long len = F.rows(), nf = F.cols();
    std::vector<long> lead(static_cast<std::size_t>(nf));
    for (long j = nf - 1, later = len; j >= 0; --j) {
      long first = 0;
      while (first < len && F(first, j) == 0.0) ++first;
      later = std::min(later, first);  // a column's rows from the smallest lead on its right
      lead[static_cast<std::size_t>(j)] = later;
    }
    constexpr long kBlockRows = 256;
    for (long r0 = 0; r0 < len; r0 += kBlockRows) {
      const long rows = std::min(kBlockRows, len - r0);
      const long cols = std::lower_bound(lead.begin(), lead.end(), r0 + rows) - lead.begin();
      if (cols == 0) continue;
      H.topLeftCorner(cols, cols)
          .selfadjointView<Eigen::Lower>()
          .rankUpdate(F.block(r0, 0, rows, cols).transpose(), w2);
    }
  }

  CachedWindow build_window(long k0, long k1, long c0, long c1, long kc0, long next, long k0_next) {
    CachedWindow w;
    const long len = k1 - k0, nf = c1 - c0, nk = c0 - kc0, nx = g_.order();
    // The last window leaves no state for a next one: its advance matrices stay zero.
    const bool last = k1 == end_;
    w.ne.H = Eigen::MatrixXd::Zero(nf, nf);
    for (const WindowSignal& sig : signals_) {
      Eigen::MatrixXd F(len, nf), K(len, nk), M = Eigen::MatrixXd::Zero(nx, next - kc0);
      for (long j = c0; j < c1; ++j) response_into(sig.order, j, k0, k1, F.col(j - c0));
      for (long j = kc0; j < c0; ++j) response_into(sig.order, j, k0, k1, K.col(j - kc0));
      for (long j = kc0; j < next && !last; ++j)
        M.col(j - kc0) = column_state(sig.order, j, k0, k0_next);
      if (sig.weight != 0) add_causal_gram(F, sig.weight * sig.weight, w.ne.H);
      w.filtered.push_back(std::move(F));
      w.known_response.push_back(std::move(K));
      w.advance_input.push_back(std::move(M));
    }
    for (long j = 1; j < nf; ++j)  // add_causal_gram fills the lower triangle
      for (long i = 0; i < j; ++i) w.ne.H(i, j) = w.ne.H(j, i);
    w.factor = std::make_unique<ScaledCholesky>(w.ne.H);
    if (powers_.rows() < len) {  // C A^i, i < len: the same for every window
      const long have = powers_.rows();
      Eigen::RowVectorXd CA = have == 0 ? Eigen::RowVectorXd(g_.C) : powers_.row(have - 1);
      if (have > 0) CA = (CA * g_.A).eval();
      powers_.conservativeResize(len, nx);
      for (long i = have; i < len; ++i) {
        powers_.row(i) = CA;
        CA = (CA * g_.A).eval();
      }
    }
    w.free_response = powers_.topRows(len);
    w.advance_state = Eigen::MatrixXd::Zero(nx, nx);
    if (!last) {
      w.advance_state = Eigen::MatrixXd::Identity(nx, nx);
      for (long i = k0; i < k0_next; ++i) w.advance_state = (g_.A * w.advance_state).eval();
    }
    for (int r = 1; r <= 3; ++r) {
      if (!command_limits_.by_order[r - 1]) continue;
      // Row k: the band of columns first_column(k) .. + degree, of which the free ones go
      // into Lf (at most min(degree + 1, nf) of them, placed inside [0, nf)).
      const long width = std::min(degree_plus_1_, nf);
      BandRows Lf;
      Lf.values.setZero(len, width);
      Lf.first.assign(len, 0);
      Eigen::MatrixXd Lk(len, nk);
      for (long k = k0; k < k1; ++k) {
        const long fc = cols_.first_column(k);
        const long lo = std::max(fc, c0) - c0, hi = std::min(fc + degree_plus_1_, c1) - c0;
        if (hi > lo) {
          const long first = std::min(lo, nf - width);
          Lf.first[k - k0] = first;
          for (long j = lo; j < hi; ++j) Lf.values(k - k0, j - first) = cols_.value(r, k, j + c0);
        }
        for (long j = kc0; j < c0; ++j) Lk(k - k0, j - kc0) = cols_.value(r, k, j);
      }
      group_band_rows(
          len, width, [&](long k) { return Lf.first[k]; },
          [&](long k) { return cols_.first_column(k + k0); }, Lf.values.data(), len, false,
          Lf.groups, Lf.group_bound);
      w.limit_orders.push_back(r);
      w.limit_free.push_back(std::move(Lf));
      w.limit_known.push_back(std::move(Lk));
    }
    return w;
  }

  /// Solves the window for pf_: the cached factor when nothing but least squares applies,
  /// else the limit QP, warm-started from the previous window's active limits.
  bool solve(const EqualityConstraints& eq, const CachedWindow& win, long k0, long len, long nf,
             const Eigen::Map<const Eigen::VectorXd>& known, WindowedResult& out) {
    static const char* command_names[] = {"limits.command.velocity", "limits.command.acceleration",
                                          "limits.command.jerk"};
    static const char* output_names[] = {"limits.output.velocity", "limits.output.acceleration",
                                         "limits.output.jerk"};
    const ScaledCholesky& f = *win.factor;
    if (!f.ok) {
      out.status = SolverStatus::kIllConditioned;
      out.message = "window at sample " + std::to_string(k0) +
                    ": the filtered basis is numerically rank deficient (reciprocal "
                    "condition " +
                    std::to_string(f.rcond) + ")";
      return false;
    }
    oracle_.reset(k0, len, ts_);
    oracle_.set_free(nf);
    limit_offsets_.resize(win.limit_orders.size());
    for (std::size_t l = 0; l < win.limit_orders.size(); ++l) {
      const int r = win.limit_orders[l];
      limit_offsets_[l].resize(len);
      limit_offsets_[l].noalias() = win.limit_known[l] * known;
      oracle_.add({command_names[r - 1], *command_limits_.by_order[r - 1], &win.limit_free[l],
                   nullptr, &limit_offsets_[l]});
    }
    for (std::size_t s = 0; s < signals_.size(); ++s)
      if (signals_[s].output_limit && signals_[s].order >= 1)
        oracle_.add({output_names[signals_[s].order - 1], *signals_[s].output_limit, nullptr,
                     &win.filtered[s], &offsets_[s]});
    pf_.resize(nf);
    if (oracle_.size() == 0) {
      if (eq.Q.rows() == 0) {  // H p = b through the cached factor of D H D
        pf_ = f.d.cwiseProduct(b_);
        f.llt.solveInPlace(pf_);
        pf_.array() *= f.d.array();
        return true;
      }
      NormalEquations ne{win.ne.H, b_, 0.0};
      const LeastSquaresSolution sol = solve_equality_constrained(ne, eq);
      if (!sol.ok) {
        out.status = SolverStatus::kIllConditioned;
        out.message = "window at sample " + std::to_string(k0) +
                      ": the filtered basis is numerically rank deficient (reciprocal "
                      "condition " +
                      std::to_string(sol.rcond) + ")";
        return false;
      }
      pf_ = sol.p;
      return true;
    }
    // The previous window's active limits, at the same samples, are a good guess here.
    warm_.clear();
    if (settings_.warm_start)
      for (const ActiveLimit& a : active_)
        if (a.sample >= k0 && a.sample < k0 + len)
          warm_.push_back(oracle_.id(a.limit, a.upper, a.sample - k0));
    const QpStatus status = qp_.solve(f, b_, eq, oracle_, {}, warm_);
    out.stats.qp_iterations += qp_.iterations();
    if (!warm_.empty()) ++out.stats.warm_started_windows;
    if (status != QpStatus::kOptimal) {
      out.status = status == QpStatus::kInfeasible      ? SolverStatus::kInfeasible
                   : status == QpStatus::kMaxIterations ? SolverStatus::kMaxIterations
                                                        : SolverStatus::kIllConditioned;
      out.message = "window at sample " + std::to_string(k0) + ": " + qp_.message();
      return false;
    }
    active_.clear();
    for (const long id : qp_.active_ids())
      active_.push_back({oracle_.limit_of(id), oracle_.upper_of(id), oracle_.sample_of(id) + k0});
    pf_ = qp_.p();
    return true;
  }

  const LinearSystem g_;
  const detail::Transition<N> A_;
  const Vec B_;
  const typename detail::Fixed<N>::Row C_;
  const ColumnSource& cols_;
  long n_;
  const std::vector<WindowSignal> signals_;
  const Eigen::VectorXd initial_;
  const DerivativeLimits command_limits_;
  const WindowSettings settings_;
  const double ts_;
  const std::function<bool(double)> progress_;
  const long degree_plus_1_;  // knot spans in a column's support
  std::map<Layout, CachedWindow> cache_;
  // Windows whose columns have no shape id (the clamped start), built ahead by prebuild():
  // by their first sample, used once.
  std::map<long, Prebuilt> prebuilt_;
  // Per (order, shape, offset <= 0) the response of such a column from rest; C A^i by rows.
  std::map<std::tuple<int, long, long>, Eigen::VectorXd> responses_;
  Eigen::MatrixXd powers_;
  // Stream position: targets from buffer_base_, coefficients from p_base_.
  std::vector<std::vector<double>> buffer_;
  long buffer_base_ = 0, received_ = 0, end_ = std::numeric_limits<long>::max();
  std::vector<double> p_;
  long p_base_ = 0;
  std::vector<Eigen::VectorXd> state_;  // carried plant state per signal at k0_
  long committed_ = 0, k0_ = 0;
  // Per-window workspaces, sized once (the steady state allocates nothing).
  struct ActiveLimit {
    std::size_t limit;
    bool upper;
    long sample;  // absolute
  };
  Layout layout_, plan_layout_;
  std::array<long, 6> none_unbuilt_at_{-1, -1, -1, -1, -1, -1};  ///< see unbuilt_plan()
  std::vector<Eigen::VectorXd> offsets_, limit_offsets_;
  Eigen::VectorXd b_, bs_, residual_, pf_, state_next_;
  WindowLimits oracle_;
  QpWorkspace qp_;
  std::vector<ActiveLimit> active_;
  std::vector<long> warm_;
};

/// A solver for the plant's order with fixed-size state arithmetic.
inline std::unique_ptr<WindowEngine> make_window_engine(
    const LinearSystem& g, const ColumnSource& cols, long columns,
    std::vector<WindowSignal> signals, Eigen::VectorXd initial, DerivativeLimits command_limits,
    WindowSettings settings, double ts, std::function<bool(double)> progress) {
  return detail::with_fixed_order(g.order(), [&]<int N>() -> std::unique_ptr<WindowEngine> {
    return std::make_unique<WindowSolver<N>>(g, cols, columns, std::move(signals),
                                             std::move(initial), command_limits, settings, ts,
                                             std::move(progress));
  });
}

}  // namespace quell::detail
