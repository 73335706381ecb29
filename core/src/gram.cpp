// (G M)^T (G M) without forming the dense filtered basis G M.
//
// Column j of G M is the plant's response to column j of M, which is non-zero only on
// [start_j, end_j). Before start_j the response is zero; on the support it is simulated; after
// end_j it is the free response C A^(k - end_j) s_j of the state s_j left at end_j. Products of
// free responses reduce to the finite-horizon observability Gramian
//   Gamma_K = sum_{l<K} (A^l)^T C^T C A^l
// and products of a free response with a simulated one to an adjoint state mu_j(k). Cost:
// O(E w nx^2) for the simulations plus O(n^2 nx^2) for the pairs, memory O(E + n^2).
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
};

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
  // Forced responses on each support, and the state each column leaves behind.
  std::vector<Eigen::Index> offset(n + 1, 0);
  for (int j = 0; j < n; ++j) offset[j + 1] = offset[j] + std::max(0, end[j] - start[j]);
  Eigen::VectorXd y(offset[n]);
  std::vector<Vec> S(n, Vec::Zero(nx));
  for (int j = 0; j < n; ++j) {
    Vec s = Vec::Zero(nx);
    for (int k = start[j]; k < end[j]; ++k) {
      const double u = M.values(k, j - M.first_col[k]);
      y(offset[j] + k - start[j]) = Ct.dot(s) + g.D * u;
      s = A * s + B * u;
    }
    S[j] = s;
  }
  Propagators<N> prop(g);
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  Vec mu(nx), gvec(nx);
  for (int j = 0; j < n; ++j) {
    const auto yj = y.segment(offset[j], end[j] - start[j]);
    // Tail of column j with itself: s_j^T Gamma_{R - end_j} s_j.
    mu = prop.gramian(R - end[j]).lazyProduct(S[j]);
    H(j, j) = yj.squaredNorm() + S[j].dot(mu);
    // Backward over the support: mu_j(k) = C^T y_j(k) + A^T mu_j(k+1), stopping at the ends of
    // the overlapping earlier columns (end_i in (start_j, end_j]), visited in decreasing i.
    int i = j - 1;
    for (int k = end[j];; --k) {
      for (; i >= 0 && end[i] == k && end[i] > start[j]; --i) {
        // Overlap: both simulated on [start_j, end_i), then i free against mu_j(end_i).
        const int len = end[i] - start[j];
        const double forced =
            len > 0 ? y.segment(offset[i] + start[j] - start[i], len).dot(yj.head(len)) : 0.0;
        H(i, j) = H(j, i) = forced + S[i].dot(mu);
      }
      if (k == start[j]) break;
      mu = At * mu + Ct * yj(k - 1 - start[j]);
    }
    // Columns that ended by start_j are free on all of column j's support and tail:
    // H_ij = s_i^T (A^(start_j - end_i))^T mu_j(start_j).
    int t = start[j];
    gvec = mu;
    for (; i >= 0; --i) {
      if (end[i] != t) {
        gvec = prop.power(t - end[i]).transpose().lazyProduct(gvec).eval();
        t = end[i];
      }
      H(i, j) = H(j, i) = S[i].dot(gvec);
    }
  }
  return H;
}

}  // namespace

Eigen::MatrixXd filtered_gram(const LinearSystem& g, const BandedMatrix& M) {
  return detail::with_fixed_order(g.order(), [&]<int N>() { return gram<N>(g, M); });
}

}  // namespace quell
