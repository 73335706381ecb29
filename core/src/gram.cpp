// (G M)^T (G M) without forming the dense filtered basis G M.
//
// Column j of G M is the plant's response to column j of M, which is non-zero only on
// [start_j, end_j). Before start_j the response is zero; on the support it is simulated; after
// end_j it is the free response C A^(k - end_j) s_j of the state s_j left at end_j. Products of
// free responses reduce to the finite-horizon observability Gramian
//   Gamma_K = sum_{l<K} (A^l)^T C^T C A^l
// and products of a free response with a simulated one to an adjoint state mu_j(k). Cost:
// O(E w nx^2) for the simulations plus O(n^2 nx^2) for the pairs, memory O(E + n^2); with a
// whole number of samples per uniform knot span the interior columns are shifted copies of one
// shape, simulated once, and the simulations cost O(m^2 h nx^2) instead.
#include <cmath>
#include <map>

#include "fixed_order.hpp"
#include "quell/filter.hpp"

namespace quell {
namespace {

/// A^d and Gamma_d for the step lengths d that occur, computed by doubling and cached.
template <int N>
class Propagators {
 public:
  using Mat = typename detail::Fixed<N>::Mat;
  explicit Propagators(const LinearSystem& g) : A_(g.A), CtC_(g.C.transpose() * g.C) {}

  const Mat& power(int d) { return get(d).first; }
  const Mat& gramian(int d) { return get(d).second; }

  /// v -> (A^d)^T v; block diagonal for a modal plant. The pair loops ask for the same d over
  /// and over (the knot spacing): the last one is kept at hand.
  const detail::Transition<N>& adjoint_power(int d) {
    if (d == last_d_) return *last_;
    auto it = adjoint_.find(d);
    if (it == adjoint_.end())
      it = adjoint_.emplace(d, detail::Transition<N>(power(d).transpose())).first;
    last_d_ = d;
    last_ = &it->second;
    return *last_;
  }

 private:
  using Pair = std::pair<Mat, Mat>;  // (A^d, Gamma_d)

  // Gamma_{a+b} = Gamma_a + (A^a)^T Gamma_b A^a. lazyProduct: at 8x8 Eigen would otherwise
  // take its general (blocked, packing) matrix product, several times slower at this size.
  static Pair combine(const Pair& a, const Pair& b) {
    const Mat gamma_b_power = b.second.lazyProduct(a.first);
    return {a.first.lazyProduct(b.first),
            a.second + a.first.transpose().lazyProduct(gamma_b_power)};
  }

  const Pair& get(int d) {
    auto it = cache_.find(d);
    if (it != cache_.end()) return it->second;
    const auto n = A_.rows();
    Pair result{Mat::Identity(n, n), Mat::Zero(n, n)};
    Pair base{A_, CtC_};
    for (int e = d; e > 0; e >>= 1) {
      if (e & 1) result = combine(result, base);
      if (e > 1) base = combine(base, base);
    }
    return cache_.emplace(d, std::move(result)).first->second;
  }

  Mat A_, CtC_;
  std::map<int, Pair> cache_;
  std::map<int, detail::Transition<N>> adjoint_;
  int last_d_ = -1;
  const detail::Transition<N>* last_ = nullptr;
};

/// Whether column b of M is column a shifted in time (all interior columns of uniform knots
/// with a whole number of samples per span). Values are compared to rounding: the basis is
/// evaluated at different parameters, so shifted copies differ in the last bits (2.6e-14 seen
/// on values <= 1 at 10^5 samples); treating them as equal changes H by as little.
bool same_shape(const BandedMatrix& M, const std::vector<int>& start, const std::vector<int>& end,
                int a, int b) {
  const int length = end[a] - start[a];
  if (end[b] - start[b] != length) return false;
  const int w = M.width;
  const double* values = M.values.data();
  const int* first = M.first_col.data();
  for (int t = 0; t < length; ++t) {
    const int ka = start[a] + t, kb = start[b] + t;
    const double va = values[std::ptrdiff_t{ka} * w + a - first[ka]];
    const double vb = values[std::ptrdiff_t{kb} * w + b - first[kb]];
    if (std::abs(va - vb) > 1e-12) return false;
  }
  return true;
}

template <int N>
Eigen::MatrixXd gram(const LinearSystem& g, const BandedMatrix& M) {
  using Vec = typename detail::Fixed<N>::Vec;
  const int R = M.rows(), n = M.cols, w = M.width, nx = g.order();
  const detail::Transition<N> A(g.A), At(g.A.transpose());
  const Vec B = g.B, Ct = g.C.transpose();
  // Support [start_j, end_j) of each column; first_col is non-decreasing.
  std::vector<int> start(n, R), end(n, R);
  for (int k = R - 1; k >= 0; --k)
    for (int c = M.first_col[k]; c < M.first_col[k] + w; ++c) start[c] = k;
  {
    int k = 0;
    for (int j = 0; j < n; ++j) {
      while (k < R && M.first_col[k] <= j) ++k;
      end[j] = k;
    }
  }
  // Columns that are shifted copies of the previous one share its shape: the forced response,
  // the state it leaves and the adjoint of the forced response are simulated once per shape.
  std::vector<int> shape(n);
  for (int j = 0; j < n; ++j)
    shape[j] = j > 0 && same_shape(M, start, end, j - 1, j) ? shape[j - 1] : j;
  // Per shape: forced response y on the support and state S left at its end; for a shape that
  // several columns share, also the adjoint nu(t) = sum_{l >= t} (A^T)^(l - t) C^T y(l) of the
  // forced response (zero at the end of the support). A column of its own instead runs the
  // adjoint recursion itself, which needs no storage (non-uniform knots: every column).
  std::vector<int> uses(n, 0);
  for (int j = 0; j < n; ++j) ++uses[shape[j]];
  std::vector<Eigen::Index> offset(n, 0), nu_offset(n, 0);
  Eigen::Index y_size = 0, nu_size = 0;
  for (int j = 0; j < n; ++j) {
    if (shape[j] != j) continue;
    const int length = std::max(0, end[j] - start[j]);
    offset[j] = y_size;
    y_size += length;
    if (uses[j] > 1) {
      nu_offset[j] = nu_size;
      nu_size += (length + 1) * nx;
    }
  }
  Eigen::VectorXd y(y_size), nu(nu_size);
  std::vector<Vec> S(n, Vec::Zero(nx));
  for (int j = 0; j < n; ++j) {
    if (shape[j] != j) continue;
    Vec s = Vec::Zero(nx);
    for (int k = start[j]; k < end[j]; ++k) {
      const double u = M.values(k, j - M.first_col[k]);
      y(offset[j] + k - start[j]) = Ct.dot(s) + g.D * u;
      A.step(s, B, u);
    }
    S[j] = s;
    if (uses[j] < 2) continue;
    const int length = std::max(0, end[j] - start[j]);
    Vec m = Vec::Zero(nx);
    nu.segment(nu_offset[j] + length * nx, nx) = m;
    for (int t = length; t > 0; --t) {
      At.step(m, Ct, y(offset[j] + t - 1));
      nu.segment(nu_offset[j] + (t - 1) * nx, nx) = m;
    }
  }
  const auto nu_at = [&](int shape_j, int t) {
    return nu.segment(nu_offset[shape_j] + t * nx, nx);
  };
  Propagators<N> prop(g);
  // tail_j = Gamma_{R - end_j} s_j, the adjoint of column j's free response after its support.
  // R - end_j grows as j falls, so each Gramian is the previous one extended by one gap:
  // Gamma_{d + gap} = Gamma_gap + (A^gap)^T Gamma_d A^gap (one product per column instead of
  // log(d) for each by doubling).
  std::vector<Vec> tails(n, Vec::Zero(nx));
  {
    using Mat = typename detail::Fixed<N>::Mat;
    Mat gramian = Mat::Zero(nx, nx);
    int horizon = 0;
    for (int j = n - 1; j >= 0; --j) {
      if (R - end[j] != horizon) {
        const int gap = R - end[j] - horizon;
        const Mat& power = prop.power(gap);
        const Mat extended =
            prop.gramian(gap) + power.transpose().lazyProduct(gramian.lazyProduct(power).eval());
        gramian = extended;
        horizon = R - end[j];
      }
      tails[j] = gramian.lazyProduct(S[shape[j]]);
    }
  }
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Vec mu(nx), gvec(nx);
  for (int j = 0; j < n; ++j) {
    const int sj = shape[j];
    const auto yj = y.segment(offset[sj], end[j] - start[j]);
    // The adjoint of column j is mu_j(k) = nu(k - start_j) + (A^T)^(end_j - k) tail_j.
    const Vec& tail = tails[j];
    H(j, j) = yj.squaredNorm() + S[sj].dot(tail);
    // Overlapping earlier columns (end_i in (start_j, end_j]), in decreasing i: both simulated
    // on [start_j, end_i), then i free against mu_j(end_i).
    const auto forced = [&](int i) {
      const int len = end[i] - start[j];
      return y.segment(offset[shape[i]] + start[j] - start[i], len).dot(yj.head(len));
    };
    int i = j - 1;
    if (uses[sj] > 1) {
      for (; i >= 0 && end[i] > start[j]; --i) {
        mu = nu_at(sj, end[i] - start[j]) + prop.adjoint_power(end[j] - end[i]) * tail;
        H(i, j) = H(j, i) = forced(i) + S[shape[i]].dot(mu);
      }
      gvec = nu_at(sj, 0) + prop.adjoint_power(end[j] - start[j]) * tail;
    } else {
      // Backward over the support: mu_j(k) = C^T y_j(k) + A^T mu_j(k+1), stopping at the ends
      // of the overlapping earlier columns.
      mu = tail;
      for (int k = end[j];; --k) {
        for (; i >= 0 && end[i] == k && end[i] > start[j]; --i) {
          H(i, j) = H(j, i) = forced(i) + S[shape[i]].dot(mu);
        }
        if (k == start[j]) break;
        At.step(mu, Ct, yj(k - 1 - start[j]));
      }
      gvec = mu;
    }
    // Columns that ended by start_j are free on all of column j's support and tail:
    // H_ij = s_i^T (A^(start_j - end_i))^T mu_j(start_j).
    int t = start[j];
    for (; i >= 0; --i) {
      if (end[i] != t) {
        gvec = prop.adjoint_power(t - end[i]) * gvec;
        t = end[i];
      }
      H(i, j) = H(j, i) = S[shape[i]].dot(gvec);
    }
  }
  return H;
}

}  // namespace

Eigen::MatrixXd filtered_gram(const LinearSystem& g, const BandedMatrix& M) {
  return detail::with_fixed_order(g.order(), [&]<int N>() { return gram<N>(g, M); });
}

}  // namespace quell
