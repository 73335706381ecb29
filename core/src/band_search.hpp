// The most violated row of banded limits (internal), shared by the full-trajectory limits
// (limits.cpp) and the windows of a limited look-ahead solve (window_solver.hpp). Row k of a
// command limit N_r has degree + 1 non-zeros from column first[k]; consecutive rows of one
// knot span share `first`: a group. Between two calls a group's values change by at most
// sum_i bound_i |p_i - at_i| since its last evaluation at `at`, which bounds its excess, so a
// search evaluates only the groups whose bound can still beat the worst excess found, in
// decreasing bound. A dual active-set QP calls it once per added row with small steps: after
// the first call most groups are skipped on the bound alone.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Dense>

namespace quell::detail {

/// Rows begin .. begin + count - 1 all start at column `first`.
struct BandGroup {
  long begin, count, first;
};

/// Groups rows 0 .. rows - 1 by knot span (rows of one span share first(k)) and bounds each
/// group's entries: bound(i, g) = max |values(k, i)| over the group's rows, with values(k, i)
/// at values[k * ld + i] when row_major, else values[i * ld + k]. Spans, not equal `first`: a
/// window's last spans share the clamped first column, and one group of them all would be
/// evaluated whole whenever any of them may be violated.
template <class First, class Span>
void group_band_rows(long rows, long width, First first, Span span, const double* values, long ld,
                     bool row_major, std::vector<BandGroup>& groups, Eigen::MatrixXd& bound) {
  groups.clear();
  for (long k = 0; k < rows; ++k) {
    if (k == 0 || span(k) != span(k - 1)) groups.push_back({k, 0, first(k)});
    ++groups.back().count;
  }
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Stride = Eigen::OuterStride<>;
  bound.resize(width, static_cast<Eigen::Index>(groups.size()));
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const BandGroup& G = groups[g];
    auto col = bound.col(static_cast<Eigen::Index>(g));
    if (row_major)
      col = Eigen::Map<const RowMajor, 0, Stride>(values + G.begin * ld, G.count, width, Stride(ld))
                .cwiseAbs()
                .colwise()
                .maxCoeff()
                .transpose();
    else
      col =
          Eigen::Map<const Eigen::MatrixXd, 0, Stride>(values + G.begin, G.count, width, Stride(ld))
              .cwiseAbs()
              .colwise()
              .maxCoeff()
              .transpose();
  }
}

class BandedLimitSearch {
 public:
  /// One banded limit |offset(k) + sum_i values(k, i) p(first + i)| <= limit. values(k, i) is
  /// values[k * ld + i] when row_major, else values[i * ld + k]. Nothing is copied: the
  /// pointers must outlive the searches.
  struct Band {
    const double* values = nullptr;
    long ld = 0;
    bool row_major = false;
    long width = 0;
    const std::vector<BandGroup>* groups = nullptr;
    const Eigen::MatrixXd* group_bound = nullptr;  // width x groups
    const double* offset = nullptr;                // one per row; nullptr: none
    double limit = 0;
  };
  struct Hit {
    std::size_t band = 0;
    long row = 0;
    bool upper = false;  // the signal is above +limit (else below -limit)
  };

  BandedLimitSearch() {
    bands_.reserve(6);
    screens_.reserve(6);
    order_.reserve(256);
  }
  /// Forgets the bands (and their screens).
  void clear() { bands_.clear(); }
  /// Adds a band; no group of it is evaluated yet. Returns its index.
  std::size_t add(const Band& band);
  std::size_t size() const { return bands_.size(); }
  const Band& band(std::size_t i) const { return bands_[i]; }

  /// If some row's relative excess (|signal| - limit) / limit at p exceeds `worst`, raises
  /// `worst` to the largest and sets `hit` to its row; returns whether it did.
  bool search(const double* p, double& worst, Hit& hit);

 private:
  struct Screen {
    Eigen::VectorXd peak;  // per group: max |value| at the last evaluation; < 0: none yet
    Eigen::MatrixXd at;    // width x groups: the group's coefficients then
  };
  struct Pending {  // a group that may hold the most violated row
    double excess_bound;
    std::size_t band, group;
  };
  std::vector<Band> bands_;
  std::vector<Screen> screens_;  // kept across clear(): their storage is reused
  std::vector<Pending> order_;
  std::vector<double> value_;  // one group's values
};

}  // namespace quell::detail
