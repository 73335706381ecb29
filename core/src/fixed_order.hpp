// Runs numerics with fixed-size Eigen types for the common plant orders: an 8x8 dynamic
// matrix-vector product costs several times the fixed-size one, and these loops run once per
// sample per basis column.
#pragma once

#include <Eigen/Dense>

namespace quell::detail {

template <int N>
struct Fixed {
  using Mat = Eigen::Matrix<double, N, N>;
  using Vec = Eigen::Matrix<double, N, 1>;
  using Row = Eigen::Matrix<double, 1, N>;
};

/// Calls f.template operator()<N>() with N = order for orders 1..12, Eigen::Dynamic otherwise.
template <class F>
decltype(auto) with_fixed_order(int order, F&& f) {
  switch (order) {
    case 1:
      return f.template operator()<1>();
    case 2:
      return f.template operator()<2>();
    case 3:
      return f.template operator()<3>();
    case 4:
      return f.template operator()<4>();
    case 5:
      return f.template operator()<5>();
    case 6:
      return f.template operator()<6>();
    case 7:
      return f.template operator()<7>();
    case 8:
      return f.template operator()<8>();
    case 10:
      return f.template operator()<10>();
    case 12:
      return f.template operator()<12>();
    default:
      return f.template operator()<Eigen::Dynamic>();
  }
}

}  // namespace quell::detail

namespace quell::detail {

/// s -> M s for the per-sample loops. Modal plants have a transition matrix of 2x2 blocks on
/// the diagonal (and so have its powers and transpose): 2 nx multiplications per step instead
/// of nx^2, in a form the compiler vectorizes. Other tridiagonal matrices take 3 nx. The
/// structure is read from exact zeros, so every form computes the same products as the dense
/// one, only without the zero terms.
template <int N>
class Transition {
 public:
  using Vec = typename Fixed<N>::Vec;

  explicit Transition(const Eigen::MatrixXd& M) : dense_(M) {
    const Eigen::Index n = M.rows();
    const auto zero_outside = [&](auto in_band) {
      for (Eigen::Index r = 0; r < n; ++r)
        for (Eigen::Index c = 0; c < n; ++c)
          if (!in_band(r, c) && M(r, c) != 0.0) return false;
      return true;
    };
    block_diagonal_ = n >= 2 && n % 2 == 0 &&
                      zero_outside([](Eigen::Index r, Eigen::Index c) { return r / 2 == c / 2; });
    tridiagonal_ = n >= 2 && !block_diagonal_ && zero_outside([](Eigen::Index r, Eigen::Index c) {
                     return r - c <= 1 && c - r <= 1;
                   });
    diag_ = M.diagonal();
    upper_ = Vec::Zero(n);
    lower_ = Vec::Zero(n);
    pair_ = Vec::Zero(n);
    for (Eigen::Index i = 0; i + 1 < n; ++i) {
      upper_(i) = M(i, i + 1);
      lower_(i + 1) = M(i + 1, i);
    }
    for (Eigen::Index i = 0; i + 1 < n; i += 2) {
      pair_(i) = M(i, i + 1);
      pair_(i + 1) = M(i + 1, i);
    }
  }

  /// s <- M s + b u in one pass: the per-sample state update of the simulation loops (and,
  /// with M = A^T and b = C^T, of the adjoint ones). Same operations in the same order as
  /// `M * s + b * u`, so the same result, without the temporaries Eigen does not inline.
  [[gnu::always_inline]] inline void step(Vec& s, const Vec& b, double u) const {
    if constexpr (N != Eigen::Dynamic && N % 2 == 0) {
      if (block_diagonal_) {
        for (int i = 0; i < N; i += 2) {
          const double s0 = s(i), s1 = s(i + 1);
          s(i) = diag_(i) * s0 + pair_(i) * s1 + b(i) * u;
          s(i + 1) = diag_(i + 1) * s1 + pair_(i + 1) * s0 + b(i + 1) * u;
        }
        return;
      }
    }
    s = (*this * s + b * u).eval();
  }

  bool block_diagonal() const { return block_diagonal_; }
  bool tridiagonal() const { return tridiagonal_; }

  // Inlined: called once per sample in the simulation loops.
  [[gnu::always_inline]] inline Vec operator*(const Vec& s) const {
    if constexpr (N == 1) {
      return dense_.lazyProduct(s).eval();
    } else {
      return apply(s);
    }
  }

 private:
  [[gnu::always_inline]] inline Vec apply(const Vec& s) const {
    if constexpr (N == Eigen::Dynamic || N % 2 == 0) {  // odd orders are never block diagonal
      if (block_diagonal_) {
        // r(2b) = M(2b, 2b) s(2b) + M(2b, 2b+1) s(2b+1), r(2b+1) likewise: pairs swapped.
        Vec swapped(s.size());
        for (Eigen::Index i = 0; i + 1 < s.size(); i += 2) {
          swapped(i) = s(i + 1);
          swapped(i + 1) = s(i);
        }
        return (diag_.cwiseProduct(s) + pair_.cwiseProduct(swapped)).eval();
      }
    }
    if (!tridiagonal_) return dense_.lazyProduct(s).eval();  // eval: no aliasing with s
    const Eigen::Index n = s.size();
    Vec r(n);
    r(0) = diag_(0) * s(0) + upper_(0) * s(1);
    for (Eigen::Index i = 1; i + 1 < n; ++i)
      r(i) = lower_(i) * s(i - 1) + diag_(i) * s(i) + upper_(i) * s(i + 1);
    r(n - 1) = lower_(n - 1) * s(n - 2) + diag_(n - 1) * s(n - 1);
    return r;
  }

  typename Fixed<N>::Mat dense_;
  Vec diag_, upper_, lower_, pair_;
  bool block_diagonal_ = false, tridiagonal_ = false;
};

}  // namespace quell::detail
