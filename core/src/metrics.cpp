// Error metrics. The contour error is exact: the nearest point on the whole desired path.
#include "quell/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace quell {
namespace {

/// Points stored row-major so that distance loops touch contiguous memory.
struct PointSet {
  int dims = 0;
  std::vector<double> xyz;
  explicit PointSet(const Eigen::MatrixXd& m) : dims(static_cast<int>(m.cols())), xyz(m.size()) {
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < m.cols(); ++c) xyz[r * dims + c] = m(r, c);
  }
  const double* operator[](Eigen::Index i) const { return xyz.data() + i * dims; }
};

template <int kDims>
double point_segment_distance2(const double* q, const double* a, const double* b, int dims_rt) {
  const int dims = kDims > 0 ? kDims : dims_rt;
  double ab2 = 0, qa_ab = 0;
  for (int d = 0; d < dims; ++d) {
    ab2 += (b[d] - a[d]) * (b[d] - a[d]);
    qa_ab += (q[d] - a[d]) * (b[d] - a[d]);
  }
  const double t = ab2 > 0 ? std::clamp(qa_ab / ab2, 0.0, 1.0) : 0.0;
  double e2 = 0;
  for (int d = 0; d < dims; ++d) {
    const double e = q[d] - a[d] - t * (b[d] - a[d]);
    e2 += e * e;
  }
  return e2;
}

/// Bounding-box tree over runs of consecutive segments. Consecutive samples are close in
/// space, so index ranges make tight boxes, also where the path dwells (rest at start and end)
/// or crosses itself, and a nearest-segment query prunes all but a few leaves.
template <int kDims>
class SegmentTree {
 public:
  SegmentTree(const PointSet& path, Eigen::Index vertices)
      : path_(path), dims_(kDims > 0 ? kDims : path.dims), segments_(vertices - 1) {
    nodes_.reserve(4 * (segments_ / kLeaf + 1));  // leaves hold kLeaf / 2 .. kLeaf segments
    build(0, segments_);
    // Per segment: start a, direction d = b - a, 1 / |d|^2 (0 for a repeated vertex), so that a
    // distance needs no division (most of a query's time is these distances).
    segment_data_.resize(static_cast<std::size_t>(segments_ * stride()));
    for (Eigen::Index i = 0; i < segments_; ++i)
      set_segment(&segment_data_[i * stride()], path_[i], path_[i + 1]);
    // Per leaf: its chord (first to last vertex) and the largest distance of its vertices from
    // it. The leaf's polyline lies within that width of the chord (distance to a segment is
    // convex), so the chord distance minus the width bounds every segment's distance: on a
    // gently curving path that skips most leaves a box cannot, when the error is large.
    chord_data_.resize(nodes_.size() * stride());
    chord_width_.assign(nodes_.size(), 0.0);
    for (std::size_t id = 0; id < nodes_.size(); ++id) {
      const Node& n = nodes_[id];
      if (n.left >= 0) continue;
      double* chord = &chord_data_[id * stride()];
      set_segment(chord, path_[n.first], path_[n.last]);
      for (Eigen::Index v = n.first + 1; v < n.last; ++v)
        chord_width_[id] = std::max(chord_width_[id], std::sqrt(distance2(path_[v], chord)));
    }
  }

  /// Squared distance from q to segment i.
  double distance2(const double* q, Eigen::Index i) const {
    return distance2(q, &segment_data_[i * stride()]);
  }

  Eigen::Index segments() const { return segments_; }

  /// The leaves whose box is nearer than sqrt(b) to the box [lo, hi]: every leaf that holds a
  /// segment nearer than sqrt(b) to a point in that box.
  void leaves_near(const double* lo, const double* hi, double b, std::vector<int>& leaves) const {
    leaves.clear();
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      if (box_box_distance2(n, lo, hi) >= b) continue;
      if (n.left < 0) {
        leaves.push_back(static_cast<int>(&n - nodes_.data()));
        continue;
      }
      stack[top++] = n.right;
      stack[top++] = n.left;
    }
  }

  /// Lowers b (squared distance) and sets nearest to any segment of the given leaves closer
  /// than b.
  void nearest_in(const std::vector<int>& leaves, const double* q, double& b,
                  Eigen::Index& nearest) const {
    for (const int leaf : leaves) {
      const Node& n = nodes_[leaf];
      if (box_distance2(n, q) >= b) continue;
      const double reach = (std::sqrt(b) + chord_width_[leaf]) * (1 + 1e-12);  // rounding
      if (distance2(q, &chord_data_[leaf * stride()]) >= reach * reach) continue;
      for (Eigen::Index i = n.first; i < n.last; ++i) {
        const double d2 = distance2(q, i);
        if (d2 < b) b = d2, nearest = i;
      }
    }
  }

 private:
  static constexpr Eigen::Index kLeaf = 16;
  static constexpr int kMaxDims = 16;
  static constexpr int kBoxDims = kDims > 0 ? kDims : kMaxDims;  // small nodes for 2-3 axes
  struct Node {
    Eigen::Index first, last;  // segments [first, last)
    int left = -1, right = -1;
    double lo[kBoxDims], hi[kBoxDims];
  };

  /// Boxes bottom-up: a leaf scans its vertices, a parent joins its children's boxes, so the
  /// build is O(vertices) instead of O(vertices log vertices).
  int build(Eigen::Index first, Eigen::Index last) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.push_back({first, last});
    if (last - first > kLeaf) {
      const Eigen::Index mid = first + (last - first) / 2;
      const int l = build(first, mid);
      const int r = build(mid, last);
      Node& n = nodes_[id];
      n.left = l;
      n.right = r;
      for (int d = 0; d < dims_; ++d) {
        n.lo[d] = std::min(nodes_[l].lo[d], nodes_[r].lo[d]);
        n.hi[d] = std::max(nodes_[l].hi[d], nodes_[r].hi[d]);
      }
      return id;
    }
    Node& n = nodes_[id];
    for (int d = 0; d < dims_; ++d) n.lo[d] = n.hi[d] = path_[first][d];
    for (Eigen::Index v = first; v <= last; ++v)
      for (int d = 0; d < dims_; ++d) {
        n.lo[d] = std::min(n.lo[d], path_[v][d]);
        n.hi[d] = std::max(n.hi[d], path_[v][d]);
      }
    return id;
  }

  // Gaps per axis as max(0, ...) without branches; kDims unrolls the loops for 2 and 3 axes.
  double box_box_distance2(const Node& n, const double* lo, const double* hi) const {
    const int dims = kDims > 0 ? kDims : dims_;
    double d2 = 0;
    for (int d = 0; d < dims; ++d) {
      const double e = std::max(std::max(n.lo[d] - hi[d], lo[d] - n.hi[d]), 0.0);
      d2 += e * e;
    }
    return d2;
  }

  double box_distance2(const Node& n, const double* q) const { return box_box_distance2(n, q, q); }

  const PointSet& path_;
  int dims_;
  Eigen::Index segments_;
  std::size_t stride() const { return 2 * dims_ + 1; }

  void set_segment(double* s, const double* a, const double* b) const {
    double length2 = 0;
    for (int d = 0; d < dims_; ++d) {
      s[d] = a[d];
      s[dims_ + d] = b[d] - a[d];
      length2 += s[dims_ + d] * s[dims_ + d];
    }
    s[2 * dims_] = length2 > 0 ? 1 / length2 : 0.0;
  }

  /// Squared distance from q to the segment stored at s (a, d, 1 / |d|^2).
  double distance2(const double* q, const double* s) const {
    const int dims = kDims > 0 ? kDims : dims_;
    double along = 0;
    for (int d = 0; d < dims; ++d) along += (q[d] - s[d]) * s[dims + d];
    const double t = std::clamp(along * s[2 * dims], 0.0, 1.0);
    double e2 = 0;
    for (int d = 0; d < dims; ++d) {
      const double e = q[d] - s[d] - t * s[dims + d];
      e2 += e * e;
    }
    return e2;
  }

  std::vector<Node> nodes_;
  std::vector<double> segment_data_;
  std::vector<double> chord_data_;   // per node (leaves only): a, d, 1 / |d|^2
  std::vector<double> chord_width_;  // per node (leaves only)
};

}  // namespace

double rms(const Eigen::VectorXd& e) {
  return e.size() ? std::sqrt(e.squaredNorm() / static_cast<double>(e.size())) : 0.0;
}

double max_abs(const Eigen::VectorXd& e) {
  return e.size() ? e.cwiseAbs().maxCoeff() : 0.0;
}

Eigen::VectorXd gradient(const Eigen::VectorXd& x, double ts) {
  const Eigen::Index n = x.size();
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  if (n < 3) {
    if (n == 2) g.setConstant((x(1) - x(0)) / ts);
    return g;
  }
  for (Eigen::Index k = 1; k + 1 < n; ++k) g(k) = (x(k + 1) - x(k - 1)) / (2 * ts);
  g(0) = (-3 * x(0) + 4 * x(1) - x(2)) / (2 * ts);
  g(n - 1) = (3 * x(n - 1) - 4 * x(n - 2) + x(n - 3)) / (2 * ts);
  return g;
}

DerivativePeaks finite_difference_peaks(const Eigen::VectorXd& x, double ts) {
  const Eigen::VectorXd v = gradient(x, ts), a = gradient(v, ts), j = gradient(a, ts);
  return {max_abs(v), max_abs(a), max_abs(j)};
}

namespace {

/// Exact nearest distances; kDims > 0 fixes the dimension at compile time (2 and 3 are common).
/// Points go in groups of consecutive samples, which lie close together: one tree walk per
/// group finds the leaves any of them can need, instead of one walk from the root per point.
template <int kDims>
void contour_errors_impl(const SegmentTree<kDims>& tree, int dims, const PointSet& points,
                         Eigen::Index np, Eigen::VectorXd& out) {
  constexpr Eigen::Index kGroup = 16;
  double bound[kGroup];
  Eigen::Index nearest[kGroup];
  double lo[16], hi[16];
  std::vector<int> leaves;
  Eigen::Index previous_nearest = 0;
  for (Eigen::Index k0 = 0; k0 < np; k0 += kGroup) {
    const Eigen::Index count = std::min(kGroup, np - k0);
    double group_bound = 0;
    for (int d = 0; d < dims; ++d) lo[d] = hi[d] = points[k0][d];
    for (Eigen::Index j = 0; j < count; ++j) {
      const double* q = points[k0 + j];
      // A tight first bound: descend along the path from the previous point's nearest segment
      // to a local minimum (the nearest point moves continuously), so that the group's walk
      // and the exact search below prune almost everything.
      Eigen::Index i_best = previous_nearest;
      double b = tree.distance2(q, i_best);
      for (int step : {1, -1})
        for (Eigen::Index i = i_best + step; i >= 0 && i < tree.segments(); i += step) {
          const double d2 = tree.distance2(q, i);
          if (d2 >= b) break;
          b = d2, i_best = i;
        }
      bound[j] = b, nearest[j] = previous_nearest = i_best;
      group_bound = std::max(group_bound, b);
      for (int d = 0; d < dims; ++d) lo[d] = std::min(lo[d], q[d]), hi[d] = std::max(hi[d], q[d]);
    }
    tree.leaves_near(lo, hi, group_bound, leaves);
    for (Eigen::Index j = 0; j < count; ++j) {
      tree.nearest_in(leaves, points[k0 + j], bound[j], nearest[j]);
      out(k0 + j) = std::sqrt(bound[j]);
    }
    previous_nearest = nearest[count - 1];
  }
}

template <int kDims>
void contour_errors_all(const PointSet& path, Eigen::Index nv,
                        const std::vector<const Eigen::MatrixXd*>& point_sets,
                        std::vector<Eigen::VectorXd>& out) {
  const SegmentTree<kDims> tree(path, nv);  // one tree for every point set
  for (std::size_t s = 0; s < point_sets.size(); ++s)
    contour_errors_impl<kDims>(tree, path.dims, PointSet(*point_sets[s]), point_sets[s]->rows(),
                               out[s]);
}

}  // namespace

std::vector<Eigen::VectorXd> contour_errors_batch(
    const Eigen::MatrixXd& path_m, const std::vector<const Eigen::MatrixXd*>& point_sets) {
  const Eigen::Index nv = path_m.rows();
  const int dims = static_cast<int>(path_m.cols());
  std::vector<Eigen::VectorXd> out;
  for (const Eigen::MatrixXd* points : point_sets) out.emplace_back(points->rows());
  const PointSet path(path_m);
  if (nv == 1 || dims > 16) {  // degenerate or very many axes: brute force
    for (std::size_t s = 0; s < point_sets.size(); ++s) {
      const PointSet points(*point_sets[s]);
      for (Eigen::Index k = 0; k < point_sets[s]->rows(); ++k) {
        double b = point_segment_distance2<0>(points[k], path[0], path[0], dims);
        for (Eigen::Index i = 0; i + 1 < nv; ++i)
          b = std::min(b, point_segment_distance2<0>(points[k], path[i], path[i + 1], dims));
        out[s](k) = std::sqrt(b);
      }
    }
    return out;
  }
  if (dims == 2)
    contour_errors_all<2>(path, nv, point_sets, out);
  else if (dims == 3)
    contour_errors_all<3>(path, nv, point_sets, out);
  else
    contour_errors_all<0>(path, nv, point_sets, out);  // 1 or 4..16 axes
  return out;
}

Eigen::VectorXd contour_errors(const Eigen::MatrixXd& path, const Eigen::MatrixXd& points) {
  return std::move(contour_errors_batch(path, {&points}).front());
}

}  // namespace quell
