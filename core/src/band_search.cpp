// Bounded group search over banded limit rows (see band_search.hpp).
#include "band_search.hpp"

#include <algorithm>
#include <limits>

namespace quell::detail {
namespace {

/// v[k] = offset[k] + sum_i values(k, i) p[i] over `count` rows, summed in column order;
/// the band width is a template constant so that the loop over rows vectorizes.
template <int W, bool RowMajor>
[[gnu::always_inline]] inline void evaluate_fixed(const double* values, long ld,
                                                  const double* offset, const double* p, long count,
                                                  double* v) {
  if (!offset) {  // its own loop: no branch per row
    for (long k = 0; k < count; ++k) {
      double s = 0.0;
      for (int i = 0; i < W; ++i) s += values[RowMajor ? k * ld + i : i * ld + k] * p[i];
      v[k] = s;
    }
    return;
  }
  for (long k = 0; k < count; ++k) {
    double s = offset[k];
    for (int i = 0; i < W; ++i) s += values[RowMajor ? k * ld + i : i * ld + k] * p[i];
    v[k] = s;
  }
}

template <bool RowMajor>
[[gnu::always_inline]] inline void evaluate_any(const double* values, long ld, long width,
                                                const double* offset, const double* p, long count,
                                                double* v) {
  switch (width) {
    case 4:
      return evaluate_fixed<4, RowMajor>(values, ld, offset, p, count, v);
    case 5:
      return evaluate_fixed<5, RowMajor>(values, ld, offset, p, count, v);
    case 6:
      return evaluate_fixed<6, RowMajor>(values, ld, offset, p, count, v);
    case 7:
      return evaluate_fixed<7, RowMajor>(values, ld, offset, p, count, v);
    case 8:
      return evaluate_fixed<8, RowMajor>(values, ld, offset, p, count, v);
    default:
      for (long k = 0; k < count; ++k) {
        double s = offset ? offset[k] : 0.0;
        for (long i = 0; i < width; ++i) s += values[RowMajor ? k * ld + i : i * ld + k] * p[i];
        v[k] = s;
      }
  }
}

/// The values of rows g.begin .. g.begin + g.count - 1 at p (the full coefficient vector).
/// Most of a binding-limits QP's time: also built for AVX2 (4 rows per instruction instead of
/// 2), picked at load time where the CPU has it. No FMA, so the sums are the same numbers.
#if defined(__GNUC__) && defined(__x86_64__) && defined(__GLIBC__)  // ifunc
__attribute__((target_clones("avx2", "default")))
#endif
void evaluate_group(const BandedLimitSearch::Band& b, const BandGroup& g, const double* p,
                    double* v) {
  const double* offset = b.offset ? b.offset + g.begin : nullptr;
  p += g.first;
  if (b.row_major)
    evaluate_any<true>(b.values + g.begin * b.ld, b.ld, b.width, offset, p, g.count, v);
  else
    evaluate_any<false>(b.values + g.begin, b.ld, b.width, offset, p, g.count, v);
}

}  // namespace

std::size_t BandedLimitSearch::add(const Band& band) {
  const std::size_t i = bands_.size();
  bands_.push_back(band);
  if (screens_.size() <= i) screens_.emplace_back();
  Screen& screen = screens_[i];
  const Eigen::Index groups = static_cast<Eigen::Index>(band.groups->size());
  screen.peak.resize(groups);
  screen.peak.setConstant(-1.0);
  screen.at.resize(band.width, groups);
  for (const BandGroup& g : *band.groups)
    if (static_cast<long>(value_.size()) < g.count)
      value_.resize(static_cast<std::size_t>(g.count));
  return i;
}

bool BandedLimitSearch::search(const double* p, double& worst, Hit& hit) {
  order_.clear();
  for (std::size_t l = 0; l < bands_.size(); ++l) {
    const Band& b = bands_[l];
    const Screen& screen = screens_[l];
    for (std::size_t gi = 0; gi < b.groups->size(); ++gi) {
      const Eigen::Index c = static_cast<Eigen::Index>(gi);
      double excess_bound = std::numeric_limits<double>::infinity();  // not evaluated yet
      if (screen.peak(c) >= 0) {
        const double* pg = p + (*b.groups)[gi].first;
        double bound = screen.peak(c);
        for (long i = 0; i < b.width; ++i)
          bound += (*b.group_bound)(i, c) * std::abs(pg[i] - screen.at(i, c));
        // The relative margin covers the rounding of the evaluation the peak came from.
        excess_bound = (bound * (1 + 1e-12) - b.limit) / b.limit;
        if (excess_bound <= worst) continue;
      }
      order_.push_back({excess_bound, l, gi});
    }
  }
  std::sort(order_.begin(), order_.end(),
            [](const Pending& a, const Pending& b) { return a.excess_bound > b.excess_bound; });
  bool found = false;
  for (const Pending& e : order_) {
    if (e.excess_bound <= worst) break;
    const Band& b = bands_[e.band];
    const BandGroup& g = (*b.groups)[e.group];
    const Eigen::Index c = static_cast<Eigen::Index>(e.group);
    Screen& screen = screens_[e.band];
    double* v = value_.data();
    evaluate_group(b, g, p, v);
    const double peak = Eigen::Map<const Eigen::VectorXd>(v, g.count).cwiseAbs().maxCoeff();
    screen.peak(c) = peak;
    screen.at.col(c) = Eigen::Map<const Eigen::VectorXd>(p + g.first, b.width);
    const double excess = (peak - b.limit) / b.limit;
    if (excess > worst) {
      long at = 0;
      while (std::abs(v[at]) != peak) ++at;
      worst = excess;
      hit = {e.band, g.begin + at, v[at] > 0};
      found = true;
    }
  }
  return found;
}

}  // namespace quell::detail
