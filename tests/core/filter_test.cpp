// The structured Gramian and adjoint against the dense filtered basis built by direct
// simulation of every column (the independent formulation of Eq. 5).
#include <random>

#include <gtest/gtest.h>

#include "fixed_order.hpp"
#include "quell/filter.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

LinearSystem discrete(const PlantModel& m, double ts) {
  return discretize_zoh(to_state_space(m), ts);
}

void expect_gram_matches_dense(const LinearSystem& g, const BandedMatrix& M) {
  const Eigen::MatrixXd Nt = filtered_basis_dense(g, M);
  const Eigen::MatrixXd expected = Nt.transpose() * Nt;
  const Eigen::MatrixXd got = filtered_gram(g, M);
  const double scale = expected.cwiseAbs().maxCoeff();
  EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-10 * scale);
}

TEST(FilteredGram, MatchesDenseForSeedPlantsAndUniformKnots) {
  const Spline s = make_spline({.degree = 5, .control_points = 21}, 1001);
  const SampledBasis b = sample_basis(s, 1001, 1e-3, 3);
  for (const auto& model : {testing::seed_x(), testing::seed_y()}) {
    const LinearSystem g = discrete(model, 1e-3);
    for (int r = 0; r <= 3; ++r) expect_gram_matches_dense(g, b.N(r));
  }
}

TEST(FilteredGram, MatchesDenseWhenInteriorColumnsAreShiftedCopies) {
  // A whole number of samples per knot span: the interior columns are shifted copies of one
  // shape and share its simulation (gram.cpp); the boundary columns are shapes of their own.
  const Spline s = make_spline({.degree = 5, .knot_spacing_samples = 40}, 2001);
  const SampledBasis b = sample_basis(s, 2001, 1e-3, 3);
  for (const auto& model : {testing::seed_x(), testing::seed_y()}) {
    const LinearSystem g = discrete(model, 1e-3);
    for (int r = 0; r <= 3; ++r) expect_gram_matches_dense(g, b.N(r));
  }
}

TEST(FilteredGram, MatchesDenseForNonUniformRationalBasisAndFeedthrough) {
  // A plant with direct feedthrough (D != 0) and a non-uniform NURBS basis with a double knot.
  const PlantModel tf = TransferFunctionModel{{0.5, 30, 900}, {1, 20, 900}};
  const LinearSystem g = discrete(tf, 2e-3);
  const SplineSpec spec{.degree = 3,
                        .knots = {0, 0, 0, 0, 0.1, 0.15, 0.4, 0.4, 0.7, 1, 1, 1, 1},
                        .weights = {1, 2, 0.5, 1, 1.5, 1, 0.8, 1, 1.2}};
  const Spline s = make_spline(spec, 301);
  const SampledBasis b = sample_basis(s, 301, 2e-3, 2);
  for (int r = 0; r <= 2; ++r) expect_gram_matches_dense(g, b.N(r));
}

TEST(FilteredGram, MatchesDenseWhenSpansHoldNoSamples) {
  // 40 control points over 61 samples: some knot spans fall between samples.
  const Spline s = make_spline({.degree = 2, .control_points = 40}, 61);
  const SampledBasis b = sample_basis(s, 61, 1e-3, 1);
  const LinearSystem g = discrete(testing::single_mode(30, 0.02), 1e-3);
  expect_gram_matches_dense(g, b.N(0));
  expect_gram_matches_dense(g, b.N(1));
}

TEST(FilteredTransposeTimes, MatchesDenseTranspose) {
  const Spline s = make_spline({.degree = 4, .control_points = 15}, 500);
  const SampledBasis b = sample_basis(s, 500, 1e-3, 0);
  const LinearSystem g = discrete(testing::seed_x(), 1e-3);
  std::mt19937 rng(7);
  std::normal_distribution<double> nd;
  Eigen::VectorXd y(500);
  for (auto& v : y) v = nd(rng);
  const Eigen::VectorXd expected = filtered_basis_dense(g, b.N(0)).transpose() * y;
  const Eigen::VectorXd got = filtered_transpose_times(g, b.N(0), y);
  EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-10 * expected.cwiseAbs().maxCoeff());
}

TEST(Simulate, AdjointIsTheTransposeOfTheForwardMap) {
  // <G u, y> = <u, G^T y> for random u, y: a law of linear algebra.
  const LinearSystem g = discrete(testing::seed_y(), 1e-4);
  std::mt19937 rng(11);
  std::normal_distribution<double> nd;
  Eigen::VectorXd u(2000), y(2000);
  for (auto& v : u) v = nd(rng);
  for (auto& v : y) v = nd(rng);
  const double lhs = simulate(g, u).dot(y), rhs = u.dot(simulate_adjoint(g, y));
  EXPECT_NEAR(lhs, rhs, 1e-10 * std::abs(lhs));
}

// The structured products of detail::Transition (block diagonal, tridiagonal) against the
// dense matrix-vector product, and which form each plant gets.
template <int N>
void expect_transition_matches_dense(const Eigen::MatrixXd& M, bool block, bool tridiagonal) {
  const detail::Transition<N> t(M);
  EXPECT_EQ(t.block_diagonal(), block);
  EXPECT_EQ(t.tridiagonal(), tridiagonal);
  std::mt19937 rng(3);
  std::normal_distribution<double> nd;
  for (int trial = 0; trial < 20; ++trial) {
    typename detail::Fixed<N>::Vec s(M.rows());
    for (auto& v : s) v = nd(rng);
    const typename detail::Fixed<N>::Vec got = t * s;
    for (Eigen::Index r = 0; r < M.rows(); ++r) {
      // Only exact zeros are skipped: at most the summation order's rounding differs.
      const double expected = M.row(r).dot(Eigen::VectorXd(s));
      EXPECT_NEAR(got(r), expected, 1e-15 * (1 + std::abs(expected))) << "row " << r;
    }
    // The fused update s <- M s + b u is the same arithmetic as the two products.
    typename detail::Fixed<N>::Vec b(M.rows()), stepped = s;
    for (auto& v : b) v = nd(rng);
    const double u = nd(rng);
    t.step(stepped, b, u);
    const typename detail::Fixed<N>::Vec two_products = (t * s + b * u).eval();
    for (Eigen::Index r = 0; r < M.rows(); ++r) EXPECT_EQ(stepped(r), two_products(r));
  }
}

TEST(Transition, ModalPlantsAndTheirPowersTakeTheBlockDiagonalForm) {
  for (const auto& model : {testing::seed_x(), testing::seed_y()}) {
    const LinearSystem g = discrete(model, 1e-4);
    Eigen::MatrixXd power = g.A;
    for (int d = 1; d < 200; ++d) power = power * g.A;  // A^200 stays block diagonal
    expect_transition_matches_dense<8>(g.A, true, false);
    expect_transition_matches_dense<8>(g.A.transpose(), true, false);
    expect_transition_matches_dense<8>(power.transpose(), true, false);
    expect_transition_matches_dense<Eigen::Dynamic>(g.A, true, false);
  }
}

TEST(Transition, OtherStructuresKeepTheirForm) {
  // Companion form of a transfer function: dense. A chain coupling the modes: tridiagonal but
  // not block diagonal. Odd order: never block diagonal.
  const LinearSystem tf = discrete(TransferFunctionModel{{900}, {1, 2, 30, 900}}, 1e-3);
  expect_transition_matches_dense<3>(tf.A, false, false);
  Eigen::MatrixXd chain = Eigen::MatrixXd::Zero(4, 4);
  for (int i = 0; i < 4; ++i) chain(i, i) = 0.9 - 0.1 * i;
  for (int i = 0; i + 1 < 4; ++i) chain(i, i + 1) = chain(i + 1, i) = 0.05 * (i + 1);
  expect_transition_matches_dense<4>(chain, false, true);
  Eigen::MatrixXd odd = Eigen::MatrixXd::Zero(3, 3);
  odd << 0.9, 0.1, 0, -0.1, 0.9, 0, 0, 0, 0.5;
  expect_transition_matches_dense<3>(odd, false, true);
}

TEST(Simulate, ModalPlantMatchesDenseRecursion) {
  // simulate() takes the block-diagonal form for the seed plant; the plain dense recursion
  // y(k) = C s + D u, s <- A s + B u is the independent reference.
  const LinearSystem g = discrete(testing::seed_x(), 1e-4);
  std::mt19937 rng(5);
  std::normal_distribution<double> nd;
  Eigen::VectorXd u(5000);
  for (auto& v : u) v = nd(rng);
  Eigen::VectorXd expected(u.size()), s = Eigen::VectorXd::Zero(g.order());
  for (Eigen::Index k = 0; k < u.size(); ++k) {
    expected(k) = g.C.dot(s) + g.D * u(k);
    s = (g.A * s + g.B * u(k)).eval();
  }
  const Eigen::VectorXd got = simulate(g, u);
  EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace quell
