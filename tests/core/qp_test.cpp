// The limit QP: KKT certificate, agreement with the unconstrained solution when no limit is
// active, limits held exactly when active, and infeasibility reported by limit and time.
#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "qp_checks.hpp"
#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/limits.hpp"
#include "quell/qp.hpp"
#include "reference.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

struct AxisProblem {
  LinearSystem g;
  SampledBasis basis;
  NormalEquations ne;
  EqualityConstraints eq;
};

/// The seed Y axis on the butterfly at the patent's limits, degree 5, 51 control points.
AxisProblem seed_y_problem() {
  const CompensationJob job = testing::load_seed_job("seed_butterfly_limits_job.json");
  AxisProblem pr;
  pr.g = discretize_zoh(to_state_space(job.axes[1].plant), job.sample_time_s);
  const int samples = static_cast<int>(job.axes[1].desired.size());
  pr.basis = sample_basis(make_spline(job.spline, samples), samples, job.sample_time_s, 3);
  pr.ne = build_normal_equations(pr.g, {{&pr.basis.N(0), job.axes[1].desired, 1.0}});
  pr.eq.Q = Eigen::MatrixXd::Zero(3, pr.basis.N(0).cols);
  for (int r = 0; r < 3; ++r) pr.eq.Q.row(r).head(6) = pr.basis.N(r).values.row(0);
  pr.eq.z = Eigen::Vector3d::Zero();  // the path starts at rest at 0
  return pr;
}

TEST(Qp, InactiveLimitsGiveTheUnconstrainedSolution) {
  AxisProblem pr = seed_y_problem();
  Limits limits;
  limits.command.velocity() = 1e6;
  limits.command.acceleration() = 1e9;
  KinematicLimitConstraints oracle(pr.basis, pr.g, limits, 1e-4);
  const QpResult qp = solve_qp(pr.ne, pr.eq, oracle);
  ASSERT_EQ(qp.status, QpStatus::kOptimal);
  EXPECT_EQ(qp.active_constraints, 0);
  const LeastSquaresSolution ls = solve_equality_constrained(pr.ne, pr.eq);
  EXPECT_LE((qp.p - ls.p).cwiseAbs().maxCoeff(), 1e-9 * ls.p.cwiseAbs().maxCoeff());
}

TEST(Qp, ActiveLimitsHoldAndTheKktCertificateChecksOut) {
  AxisProblem pr = seed_y_problem();
  const Eigen::VectorXd unconstrained = solve_equality_constrained(pr.ne, pr.eq).p;
  const double peak_v = (pr.basis.N(1) * unconstrained).cwiseAbs().maxCoeff();
  const double peak_a = (pr.basis.N(2) * unconstrained).cwiseAbs().maxCoeff();
  Limits limits;  // well below what the unconstrained command needs
  limits.command.velocity() = 0.9 * peak_v;
  limits.command.acceleration() = 0.8 * peak_a;
  limits.output.velocity() = 0.95 * peak_v;
  KinematicLimitConstraints oracle(pr.basis, pr.g, limits, 1e-4);
  const QpResult qp = solve_qp(pr.ne, pr.eq, oracle);
  ASSERT_EQ(qp.status, QpStatus::kOptimal) << qp.message;
  EXPECT_GT(qp.active_constraints, 0);
  // Every limit holds to 1e-9 relative (issue 3).
  EXPECT_LE((pr.basis.N(1) * qp.p).cwiseAbs().maxCoeff(),
            limits.command.velocity().value() * (1 + 1e-9));
  EXPECT_LE((pr.basis.N(2) * qp.p).cwiseAbs().maxCoeff(),
            limits.command.acceleration().value() * (1 + 1e-9));
  EXPECT_LE(simulate(pr.g, pr.basis.N(1) * qp.p).cwiseAbs().maxCoeff(),
            limits.output.velocity().value() * (1 + 1e-9));
  EXPECT_LE(oracle.worst_ratio(qp.p), 1 + 1e-9);
  // KKT, and Q p = z.
  testing::expect_kkt(pr.ne, pr.eq, qp, oracle);
  EXPECT_LE((pr.eq.Q * qp.p - pr.eq.z).cwiseAbs().maxCoeff(),
            1e-14 * pr.eq.Q.cwiseAbs().maxCoeff() * qp.p.cwiseAbs().maxCoeff());
}

TEST(Qp, WarmStartReachesTheColdStartOptimum) {
  // The optimum of a strictly convex QP is unique, so a guessed start set may change the path
  // but not the result. Guesses: the exact active set; and a bad one (half of it, the
  // opposite bounds at the same samples, which are dependent on or contradict the right ones,
  // and rows at samples where no limit binds).
  AxisProblem pr = seed_y_problem();
  const Eigen::VectorXd unconstrained = solve_equality_constrained(pr.ne, pr.eq).p;
  Limits limits;
  limits.command.velocity() = 0.9 * (pr.basis.N(1) * unconstrained).cwiseAbs().maxCoeff();
  limits.command.acceleration() = 0.8 * (pr.basis.N(2) * unconstrained).cwiseAbs().maxCoeff();
  KinematicLimitConstraints oracle(pr.basis, pr.g, limits, 1e-4);
  const ScaledCholesky factor(pr.ne.H);
  ASSERT_TRUE(factor.ok);
  QpWorkspace ws;
  ASSERT_EQ(ws.solve(factor, pr.ne.b, pr.eq, oracle), QpStatus::kOptimal) << ws.message();
  const Eigen::VectorXd cold = ws.p();
  const std::vector<long> active(ws.active_ids().begin(), ws.active_ids().end());
  const int cold_iterations = ws.iterations();
  ASSERT_GE(active.size(), 2u);
  const double scale = cold.cwiseAbs().maxCoeff();

  ASSERT_EQ(ws.solve(factor, pr.ne.b, pr.eq, oracle, {}, active), QpStatus::kOptimal);
  EXPECT_LE((ws.p() - cold).cwiseAbs().maxCoeff(), 1e-10 * scale);
  EXPECT_EQ(ws.warm_kept(), static_cast<int>(active.size()));
  EXPECT_LT(ws.iterations(), cold_iterations);

  const long rows = pr.basis.N(0).rows();  // ids: (limit * 2 + lower) * rows + sample
  std::vector<long> bad;
  for (std::size_t i = 0; i < active.size(); i += 2) bad.push_back(active[i]);
  for (const long id : active) {
    const long block = id / rows, k = id % rows;
    bad.push_back((block ^ 1) * rows + k);                       // the opposite bound
    bad.push_back(block * rows + std::min(rows - 1, k + 1500));  // 0.15 s later
  }
  ASSERT_EQ(ws.solve(factor, pr.ne.b, pr.eq, oracle, {}, bad), QpStatus::kOptimal);
  EXPECT_LE((ws.p() - cold).cwiseAbs().maxCoeff(), 1e-10 * scale);
  EXPECT_LE(oracle.worst_ratio(ws.p()), 1 + 1e-9);
  std::vector<long> warm_active(ws.active_ids().begin(), ws.active_ids().end());
  std::vector<long> cold_active = active;
  std::sort(warm_active.begin(), warm_active.end());
  std::sort(cold_active.begin(), cold_active.end());
  EXPECT_EQ(warm_active, cold_active);
}

/// Dense rows a_i^T p >= c_i, scanned in full.
class DenseRows : public ConstraintOracle {
 public:
  Eigen::MatrixXd A;  // one row per constraint
  Eigen::VectorXd c;
  long most_violated(const Eigen::VectorXd& p, double tolerance) override {
    Eigen::Index worst = 0;
    const double excess = (c - A * p).maxCoeff(&worst);
    return excess > tolerance ? static_cast<long>(worst) : -1;
  }
  LinearConstraint constraint(long id) override { return {A.row(id).transpose(), c(id)}; }
  std::string describe(long id) const override { return "row " + std::to_string(id); }
};

TEST(Qp, RandomProblemsWithManyDropsMeetTheKktConditions) {
  // The Schur complement's factor is updated as rows come and go (no refactoring): random
  // strictly convex QPs whose solves drop many rows must still end at a KKT point, which for a
  // convex QP is the optimum.
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  int drops = 0;
  for (int trial = 0; trial < 30; ++trial) {
    const int n = 12, m = 200;
    Eigen::MatrixXd F(n + 5, n);
    for (int i = 0; i < F.rows(); ++i)
      for (int j = 0; j < n; ++j) F(i, j) = normal(rng);
    NormalEquations ne{F.transpose() * F, Eigen::VectorXd(n), 0.0};
    for (int j = 0; j < n; ++j) ne.b(j) = 10 * normal(rng);
    EqualityConstraints eq{Eigen::MatrixXd(1, n), Eigen::VectorXd::Constant(1, 0.5)};
    for (int j = 0; j < n; ++j) eq.Q(0, j) = normal(rng);
    DenseRows rows;  // |a_i^T p| <= 1 for random a_i: neighbouring rows nearly parallel
    rows.A.resize(2 * m, n);
    rows.c = Eigen::VectorXd::Constant(2 * m, -1.0);
    Eigen::RowVectorXd a(n);
    for (int j = 0; j < n; ++j) a(j) = normal(rng);
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < n; ++j) a(j) = 0.9 * a(j) + 0.45 * normal(rng);
      rows.A.row(2 * i) = -a;
      rows.A.row(2 * i + 1) = a;
    }
    const QpResult qp = solve_qp(ne, eq, rows);
    ASSERT_EQ(qp.status, QpStatus::kOptimal) << qp.message;
    // adds - drops = active and adds + drops = iterations
    drops += (qp.iterations - qp.active_constraints) / 2;
    EXPECT_LE((rows.c - rows.A * qp.p).maxCoeff(), 1e-9);  // feasible
    Eigen::VectorXd residual = ne.H * qp.p - ne.b - eq.Q.transpose() * qp.equality_multipliers;
    for (std::size_t i = 0; i < qp.active_ids.size(); ++i) {
      const long id = qp.active_ids[i];
      EXPECT_GE(qp.active_multipliers[i], 0.0);
      EXPECT_NEAR(rows.A.row(id).dot(qp.p), rows.c(id), 1e-9);
      residual -= qp.active_multipliers[i] * rows.A.row(id).transpose();
    }
    EXPECT_LE(residual.cwiseAbs().maxCoeff(), 1e-8 * ne.b.cwiseAbs().maxCoeff()) << trial;
    EXPECT_NEAR(eq.Q.row(0).dot(qp.p), 0.5, 1e-12);
  }
  EXPECT_GT(drops, 30);  // the drop path ran, often
}

TEST(Qp, InfeasibleStartVelocityNamesTheLimitAndTime) {
  // A ramp starting at 7.5 units/s with a 5 units/s limit: the initial condition (command
  // velocity at t = 0 equals the desired's) contradicts the limit at t = 0.
  CompensationJob job;
  job.sample_time_s = 1e-3;
  job.axes.push_back(
      {"x", Eigen::VectorXd::LinSpaced(401, 0.0, 3.0), testing::single_mode(5, 0.05)});
  job.spline = {.degree = 3, .control_points = 12};
  job.limits.command.velocity() = 5.0;
  const CompensationResult res = compensate(job);
  EXPECT_EQ(res.solver.status, SolverStatus::kInfeasible);
  EXPECT_TRUE(res.axes.empty());  // no command that breaks the limit is returned
  EXPECT_NE(res.solver.message.find("limits.command.velocity (5) is below"), std::string::npos)
      << res.solver.message;
  EXPECT_NE(res.solver.message.find("at t = 0 s"), std::string::npos) << res.solver.message;
}

TEST(Compensate, SeedJobWithPatentLimitsHoldsThemAndStaysAccurate) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_limits_job.json");
  // On this path the unconstrained commands stay under 8000 mm/s^2 (see README); tighter
  // limits below the unconstrained peaks make the QP work.
  job.limits.command.velocity() = 60.0;
  job.limits.command.acceleration() = 4500.0;
  const CompensationResult limited = compensate(job);
  ASSERT_TRUE(limited.succeeded()) << limited.solver.message;
  job.limits = {};
  const CompensationResult free = compensate(job);
  for (std::size_t a = 0; a < 2; ++a) {
    const AxisMetrics& m = limited.axes[a].metrics;
    EXPECT_LE(m.command_peak.velocity, 60.0 * (1 + 1e-9));
    EXPECT_LE(m.command_peak.acceleration, 4500.0 * (1 + 1e-9));
    // Still far better than no compensation.
    EXPECT_LT(m.rms_error, 0.2 * m.uncompensated_rms_error);
  }
  // The X axis needs more than 4500 mm/s^2 unconstrained, so its limit was active.
  EXPECT_GT(free.axes[0].metrics.command_peak.acceleration, 4500.0);
}

}  // namespace
}  // namespace quell
