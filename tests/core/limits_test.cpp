// The full-trajectory limits' violated-row search (core/src/limits.cpp): command rows are
// searched by knot-span group with drift bounds (core/src/band_search.hpp), so it is checked
// against an exhaustive scan of every sample of every limit, on random jobs: the same row at
// every QP iterate, the same QP result, and every limit held.
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "qp_checks.hpp"
#include "quell/filter.hpp"
#include "quell/limits.hpp"
#include "quell/qp.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

/// Every row of every limit, from N_r p and G N_r p directly. Ids as limits.cpp numbers them
/// (the encoding qp_test.cpp also relies on): (limit * 2 + lower) * rows + sample, with the
/// limits in the order velocity, acceleration, jerk, command before output.
class ExhaustiveScan : public ConstraintOracle {
 public:
  ExhaustiveScan(KinematicLimitConstraints& inner, const SampledBasis& basis, const LinearSystem& g,
                 const Limits& limits)
      : inner_(inner), basis_(basis), g_(g) {
    for (int r = 1; r <= 3; ++r) {
      if (limits.command.by_order[r - 1])
        limits_.push_back({false, r, *limits.command.by_order[r - 1]});
      if (limits.output.by_order[r - 1])
        limits_.push_back({true, r, *limits.output.by_order[r - 1]});
    }
  }
  long most_violated(const Eigen::VectorXd& p, double tolerance) override {
    const long rows = basis_.N(0).rows();
    long worst_id = -1;
    double worst = tolerance;
    for (std::size_t l = 0; l < limits_.size(); ++l) {
      const Eigen::VectorXd command = basis_.N(limits_[l].order) * p;
      const Eigen::VectorXd s = limits_[l].output ? simulate(g_, command) : command;
      for (long k = 0; k < rows; ++k) {
        const double excess = (std::abs(s(k)) - limits_[l].value) / limits_[l].value;
        if (excess > worst)
          worst = excess, worst_id = (static_cast<long>(l) * 2 + (s(k) > 0 ? 0 : 1)) * rows + k;
      }
    }
    return worst_id;
  }
  LinearConstraint constraint(long id) override { return inner_.constraint(id); }
  std::string describe(long id) const override { return inner_.describe(id); }

 private:
  struct Limit {
    bool output;
    int order;
    double value;
  };
  KinematicLimitConstraints& inner_;
  const SampledBasis& basis_;
  const LinearSystem& g_;
  std::vector<Limit> limits_;
};

struct RandomJob {
  LinearSystem g;
  SampledBasis basis;
  NormalEquations ne;
  EqualityConstraints eq;
  Limits limits;
  Eigen::VectorXd unconstrained;
};

/// A random one-mode plant, multi-sine path at rest at t = 0, spline of random degree (band
/// widths 4..10, both the fixed-width and the general evaluation) and size, and limits at
/// 50-95 % of the unconstrained command's peaks (some on the output), so that they bind.
RandomJob random_job(std::mt19937& rng, int trial) {
  std::uniform_real_distribution<double> u(0, 1);
  RandomJob j;
  const double ts = 1e-4;
  const int samples = 1500 + static_cast<int>(2500 * u(rng));
  j.g = discretize_zoh(to_state_space(testing::single_mode(15 + 40 * u(rng), 0.02 + 0.3 * u(rng))),
                       ts);
  Eigen::VectorXd x(samples);
  const double f1 = 1 + 4 * u(rng), f2 = 2 + 6 * u(rng), a2 = u(rng);
  for (int k = 0; k < samples; ++k) {
    const double t = k * ts * 10, ramp = std::min(1.0, t * t);
    x(k) = ramp * (std::sin(f1 * t) + a2 * std::sin(f2 * t + 1));
  }
  SplineSpec spec;
  spec.degree = 3 + trial % 7;
  spec.control_points = 15 + static_cast<int>(45 * u(rng));
  j.basis = sample_basis(make_spline(spec, samples), samples, ts, 3);
  j.ne = build_normal_equations(j.g, {{&j.basis.N(0), x, 1.0}});
  j.eq.Q = Eigen::MatrixXd::Zero(2, j.basis.N(0).cols);
  for (int r = 0; r < 2; ++r) j.eq.Q.row(r).head(j.basis.N(r).width) = j.basis.N(r).values.row(0);
  j.eq.z = Eigen::Vector2d::Zero();
  j.unconstrained = solve_equality_constrained(j.ne, j.eq).p;
  for (int r = 1; r <= 3; ++r) {
    const double peak = (j.basis.N(r) * j.unconstrained).cwiseAbs().maxCoeff();
    if (u(rng) < 0.8) j.limits.command.by_order[r - 1] = (0.5 + 0.45 * u(rng)) * peak;
  }
  if (trial % 3 == 2) {
    const double peak = simulate(j.g, j.basis.N(1) * j.unconstrained).cwiseAbs().maxCoeff();
    j.limits.output.velocity() = (0.7 + 0.25 * u(rng)) * peak;
  }
  if (!j.limits.any())
    j.limits.command.velocity() = 0.8 * (j.basis.N(1) * j.unconstrained).cwiseAbs().maxCoeff();
  return j;
}

TEST(KinematicLimits, GroupSearchFindsTheRowAnExhaustiveScanFinds) {
  // Iterates that move towards the unconstrained optimum with steps of every size, as in a
  // dual active-set solve: the search keeps its group bounds from one call to the next.
  std::mt19937 rng(11);
  std::normal_distribution<double> normal;
  int violated = 0, clean = 0;
  for (int trial = 0; trial < 14; ++trial) {
    RandomJob j = random_job(rng, trial);
    KinematicLimitConstraints oracle(j.basis, j.g, j.limits, 1e-4);
    ExhaustiveScan scan(oracle, j.basis, j.g, j.limits);
    const double scale = j.unconstrained.cwiseAbs().maxCoeff();
    Eigen::VectorXd p = j.unconstrained;
    for (Eigen::Index i = 0; i < p.size(); ++i) p(i) += 0.3 * scale * normal(rng);
    for (int step = 0; step < 40; ++step) {
      const double size = scale * std::pow(10.0, -1.0 - 3.0 * (step % 4) / 3);
      p = 0.5 * (p + j.unconstrained) + 0.5 * (step % 5 == 4 ? 0.0 : 1.0) * (p - j.unconstrained);
      for (Eigen::Index i = 0; i < p.size(); ++i) p(i) += size * normal(rng);
      const long expected = scan.most_violated(p, 1e-9);
      ASSERT_EQ(oracle.most_violated(p, 1e-9), expected) << "trial " << trial << " step " << step;
      (expected < 0 ? clean : violated) += 1;
    }
  }
  EXPECT_GT(violated, 100);  // both outcomes were exercised
  EXPECT_GT(clean, 5);
}

TEST(KinematicLimits, GroupSearchQpEqualsTheExhaustiveScanQpAndHoldsEveryLimit) {
  std::mt19937 rng(5);
  int binding = 0;
  for (int trial = 0; trial < 14; ++trial) {
    RandomJob j = random_job(rng, trial);
    KinematicLimitConstraints oracle(j.basis, j.g, j.limits, 1e-4);
    KinematicLimitConstraints inner(j.basis, j.g, j.limits, 1e-4);
    ExhaustiveScan scan(inner, j.basis, j.g, j.limits);
    const QpResult fast = solve_qp(j.ne, j.eq, oracle);
    const QpResult reference = solve_qp(j.ne, j.eq, scan);
    ASSERT_EQ(fast.status, reference.status) << "trial " << trial << ": " << fast.message;
    EXPECT_EQ(fast.message, reference.message);
    if (fast.status != QpStatus::kOptimal) continue;
    EXPECT_EQ(fast.iterations, reference.iterations) << "trial " << trial;
    EXPECT_EQ(fast.active_ids, reference.active_ids) << "trial " << trial;
    EXPECT_LE((fast.p - reference.p).cwiseAbs().maxCoeff(),
              1e-10 * reference.p.cwiseAbs().maxCoeff());
    // Every limit holds to 1e-9 relative, checked from N_r p and G N_r p directly.
    for (int r = 1; r <= 3; ++r) {
      if (const auto& L = j.limits.command.by_order[r - 1]) {
        EXPECT_LE((j.basis.N(r) * fast.p).cwiseAbs().maxCoeff(), *L * (1 + 1e-9)) << trial;
      }
      if (const auto& L = j.limits.output.by_order[r - 1]) {
        EXPECT_LE(simulate(j.g, j.basis.N(r) * fast.p).cwiseAbs().maxCoeff(), *L * (1 + 1e-9))
            << trial;
      }
    }
    testing::expect_kkt(j.ne, j.eq, fast, oracle, "trial " + std::to_string(trial));
    binding += fast.active_constraints > 0 ? 1 : 0;
  }
  EXPECT_GE(binding, 10);  // the limits bound in most jobs
}

}  // namespace
}  // namespace quell
