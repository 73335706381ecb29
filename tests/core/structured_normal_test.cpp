// The stage-form normal matrix (core/src/structured_normal.cpp) against the dense path. The
// expected values are independent of the code under test: H comes from gram.cpp (column
// simulations and observability Gramians, itself checked against the dense filtered basis in
// filter_test.cpp) and is solved by Eigen's dense Cholesky; the stage form shares neither.
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "limits_ipm.hpp"
#include "quell/filter.hpp"
#include "quell/job.hpp"
#include "quell/least_squares.hpp"
#include "structured_normal.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

double relative(const Eigen::VectorXd& got, const Eigen::VectorXd& expected) {
  return (got - expected).norm() / expected.norm();
}

/// Plants of every kind the stage form must handle: modal (block-diagonal transition), a
/// transfer function with zeros, a non-minimum-phase zpk, the seed axes.
std::vector<PlantModel> plants(std::mt19937& rng) {
  std::uniform_real_distribution<double> f(8, 60), z(0.01, 0.4);
  const double w1 = 2 * M_PI * f(rng), w2 = 2 * M_PI * f(rng), z1 = z(rng), z2 = z(rng);
  ModalModel modal{
      {{w1 / (2 * M_PI), z1, 0.7 * w1 * w1, 3.0}, {w2 / (2 * M_PI), z2, 0.3 * w2 * w2, -1.0}}};
  // (s/a + 1) / ((s^2 + 2 z1 w1 s + w1^2)/w1^2 (s / 300 + 1)): a zero, a real pole.
  const double a = 2 * M_PI * f(rng);
  TransferFunctionModel tf{{w1 * w1 * 300 / a, w1 * w1 * 300},
                           {1, 2 * z1 * w1 + 300, w1 * w1 + 600 * z1 * w1, 300 * w1 * w1}};
  // A right-half-plane zero at +b: k (s - b) / ((s + c) (s^2 + 2 z2 w2 s + w2^2)), DC gain 1.
  const double b = 2 * M_PI * f(rng), c = 2 * M_PI * 30;
  ZpkModel nmp{
      {{b, 0}},
      {{-c, 0}, {-z2 * w2, w2 * std::sqrt(1 - z2 * z2)}, {-z2 * w2, -w2 * std::sqrt(1 - z2 * z2)}},
      -c * w2 * w2 / b};
  return {modal, tf, nmp, testing::seed_x(), testing::seed_y()};
}

/// Clamped knots with interior knots at random spacings (non-uniform).
Spline random_knots(std::mt19937& rng, int degree, int interior, int samples) {
  std::uniform_real_distribution<double> gap(0.3, 1.7);
  std::vector<double> cuts{0};
  for (int i = 0; i <= interior; ++i) cuts.push_back(cuts.back() + gap(rng));
  SplineSpec spec{.degree = degree};
  for (int i = 0; i < degree; ++i) spec.knots.push_back(0);
  for (double c : cuts) spec.knots.push_back(c / cuts.back());
  for (int i = 0; i < degree; ++i) spec.knots.push_back(1);
  return make_spline(spec, samples);
}

struct Case {
  LinearSystem g;
  SampledBasis basis;
  std::vector<TrackingTerm> terms;
};

Case make_case(const PlantModel& model, const Spline& spline, int samples, double ts,
               const std::array<double, 3>& weights, std::mt19937& rng) {
  Case c{discretize_zoh(to_state_space(model), ts), sample_basis(spline, samples, ts, 3), {}};
  std::normal_distribution<double> noise;
  for (int r = 0; r <= 3; ++r) {
    const double w = r == 0 ? 1.0 : weights[r - 1];
    if (w == 0) continue;
    Eigen::VectorXd y(samples);
    for (int k = 0; k < samples; ++k) y(k) = noise(rng);
    c.terms.push_back({&c.basis.N(r), y, w});
  }
  return c;
}

void expect_same_as_dense(const Case& c, const std::string& what) {
  const NormalEquations ne = build_normal_equations(c.g, c.terms);
  const detail::StructuredNormal s(c.g, c.terms);
  ASSERT_TRUE(detail::structured_form_applies(c.terms));
  ASSERT_TRUE(s.ok()) << what << " rcond " << s.rcond();
  EXPECT_LE(relative(s.diagonal(), ne.H.diagonal()), 1e-11) << what;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise;
  Eigen::VectorXd v(ne.H.rows());
  for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = noise(rng);
  EXPECT_LE(relative(s.multiply(v), ne.H * v), 1e-11) << what;
  // The unconstrained and the initial-condition (Eq. 12) solutions.
  EqualityConstraints eq;
  eq.Q = Eigen::MatrixXd::Zero(2, ne.H.rows());
  eq.Q.row(0).head(3) << 1.0, 0.5, 0.25;
  eq.Q.row(1).head(3) << -1.0, 1.0, 0.0;
  eq.z = Eigen::Vector2d(0.3, -0.2);
  for (const EqualityConstraints& e : {EqualityConstraints{}, eq}) {
    const LeastSquaresSolution dense = solve_equality_constrained(ne, e);
    ASSERT_TRUE(dense.ok) << what;
    const LeastSquaresSolution got = solve_equality_constrained(s, ne.b, e);
    ASSERT_TRUE(got.ok) << what;
    EXPECT_LE(relative(got.p, dense.p), 1e-9) << what << " with " << e.Q.rows() << " equalities";
    EXPECT_LE(relative(normal_right_hand_side(c.g, c.terms), ne.b), 1e-14) << what;
  }
  // The condition estimates agree in order of magnitude (both are estimates).
  const ScaledCholesky f(ne.H);
  EXPECT_LT(std::abs(std::log10(s.rcond() / f.rcond)), 1.0) << what;
}

TEST(StructuredNormal, EqualsDenseOnRandomPlantsUniformKnots) {
  std::mt19937 rng(1);
  const int samples = 3001;
  const double ts = 1e-3;
  for (const double spacing : {40.0, 37.5}) {  // whole and fractional samples per span
    const Spline spline = make_spline({.degree = 5, .knot_spacing_samples = spacing}, samples);
    int i = 0;
    for (const PlantModel& model : plants(rng)) {
      const Case c = make_case(model, spline, samples, ts, {0, 0, 0}, rng);
      expect_same_as_dense(c,
                           "plant " + std::to_string(i++) + ", spacing " + std::to_string(spacing));
    }
  }
}

TEST(StructuredNormal, EqualsDenseOnRandomNonUniformKnotsAndTrackingWeights) {
  std::mt19937 rng(2);
  const int samples = 2001;
  const double ts = 1e-3;
  for (int trial = 0; trial < 3; ++trial) {
    const Spline spline = random_knots(rng, 3 + trial, 40, samples);
    int i = 0;
    for (const PlantModel& model : plants(rng)) {
      const Case c =
          make_case(model, spline, samples, ts, {2e-2, 1e-4, trial == 2 ? 1e-6 : 0}, rng);
      expect_same_as_dense(c, "trial " + std::to_string(trial) + ", plant " + std::to_string(i++));
    }
  }
}

/// compensate() on one job through both paths (the crossovers moved to force each: 0 takes the
/// stage form and, for command limits, the interior-point method; 1 << 30 the dense path).
CompensationResult compensate_with(const CompensationJob& job, int structured_from,
                                   int ipm_from = 0) {
  int& threshold = detail::structured_min_control_points();
  int& ipm = detail::ipm_min_control_points();
  const int saved = threshold, saved_ipm = ipm;
  threshold = structured_from;
  ipm = ipm_from;
  CompensationResult r = compensate(job);
  threshold = saved;
  ipm = saved_ipm;
  return r;
}

CompensationJob seed_like_job(int samples, double spacing) {
  CompensationJob job;
  job.sample_time_s = 1e-4;
  Eigen::VectorXd x(samples);
  for (int k = 0; k < samples; ++k) {
    const double t = static_cast<double>(k) / (samples - 1);
    x(k) = 5 * (1 - std::cos(2 * M_PI * t)) + 2 * std::sin(6 * M_PI * t) * t;
  }
  job.axes.push_back({"x", x, testing::seed_x()});
  job.spline = {.degree = 5, .knot_spacing_samples = spacing};
  return job;
}

void expect_paths_agree(const CompensationJob& job, const std::string& what) {
  const CompensationResult dense = compensate_with(job, 1 << 30);
  const CompensationResult structured = compensate_with(job, 0);
  ASSERT_TRUE(dense.succeeded()) << what << ": " << dense.solver.message;
  ASSERT_TRUE(structured.succeeded()) << what << ": " << structured.solver.message;
  const AxisResult &a = dense.axes[0], &b = structured.axes[0];
  EXPECT_LE(relative(b.control_points, a.control_points), 1e-9) << what;
  EXPECT_LE(relative(b.command, a.command), 1e-9) << what;
  EXPECT_LE(relative(b.desired - b.predicted_output, a.desired - a.predicted_output), 1e-6)
      << what;  // the error is ~1e-4 of the path: 1e-9 of the path is 1e-5 of the error
}

TEST(StructuredNormal, CompensateEqualsDenseWithInitialConditionsTrackingAndSettle) {
  CompensationJob job = seed_like_job(20001, 100);
  expect_paths_agree(job, "default initial conditions");
  job.initial_derivatives = -1;
  expect_paths_agree(job, "no initial conditions");
  job.initial_derivatives = 3;
  job.tracking_weights = {1e-3, 1e-6, 0};
  expect_paths_agree(job, "tracking weights");
  job.settle_s = 0.3;
  expect_paths_agree(job, "tracking weights and settle");
  job.spline = {.degree = 4, .control_points = 151};  // fractional samples per span
  expect_paths_agree(job, "control points, settle");
}

/// The limits QP through both paths: the dual active set on the dense factor, and on the stage
/// form the interior-point method for command limits (limits_ipm.cpp) or the dual active set
/// when an output limit is set.
void expect_limited_paths_agree(const CompensationJob& job, const std::string& what) {
  const CompensationResult dense = compensate_with(job, 1 << 30);
  const CompensationResult structured = compensate_with(job, 0);
  ASSERT_TRUE(dense.succeeded()) << what << ": " << dense.solver.message;
  ASSERT_TRUE(structured.succeeded()) << what << ": " << structured.solver.message;
  EXPECT_GT(dense.solver.iterations, 2) << what;  // the limits bind
  EXPECT_LE(relative(structured.axes[0].control_points, dense.axes[0].control_points), 1e-9)
      << what << ": " << structured.solver.iterations << " structured iterations";
  const DerivativePeaks& peak = structured.axes[0].metrics.command_peak;
  const auto& limit = job.limits.command;
  const double peaks[] = {peak.velocity, peak.acceleration, peak.jerk};
  for (int r = 0; r < 3; ++r) {
    const double bound = limit.by_order[r].value_or(std::numeric_limits<double>::infinity());
    EXPECT_LE(peaks[r], bound * (1 + 1e-9)) << what << ", order " << r + 1;
  }
}

TEST(StructuredNormal, CompensateEqualsDenseWithBindingLimits) {
  CompensationJob job = seed_like_job(20001, 100);
  const DerivativePeaks free = compensate(job).axes.at(0).metrics.command_peak;
  job.limits.command.velocity() = 0.8 * free.velocity;
  job.limits.command.acceleration() = 0.8 * free.acceleration;
  expect_limited_paths_agree(job, "velocity and acceleration");
  const CompensationResult active = compensate_with(job, 0, 1 << 30);  // dual active set, stage
  const CompensationResult dense = compensate_with(job, 1 << 30);
  ASSERT_TRUE(active.succeeded()) << active.solver.message;
  EXPECT_LE(relative(active.axes[0].control_points, dense.axes[0].control_points), 1e-9);
  job.limits.command.jerk() = 0.7 * free.jerk;
  job.initial_derivatives = 1;
  expect_limited_paths_agree(job, "velocity, acceleration and jerk");
  job.limits.command = {};
  job.limits.output.velocity() = 0.8 * free.velocity;  // dual active set on the stage form
  expect_limited_paths_agree(job, "output velocity");
}

TEST(StructuredNormal, CancelStopsTheLimitSolve) {
  CompensationJob job = seed_like_job(100001, 100);
  job.limits.command.velocity() = 10;
  bool late = false;
  int& ipm = detail::ipm_min_control_points();
  const int saved = ipm;
  ipm = 0;
  const CompensationResult r = compensate(job, [&](double f) {
    late = late || f > 0.3;  // past the factorization: inside the interior-point iterations
    return !(late && f > 0.35);
  });
  ipm = saved;
  EXPECT_EQ(r.solver.status, SolverStatus::kCancelled) << r.solver.message;
  EXPECT_TRUE(r.axes.empty());
}

TEST(StructuredNormal, CancelStopsTheActiveSetSolve) {
  // Output limits take the dual active set, one O(n q) step per row: a long job spends most
  // of its time there, so cancel is asked before every step (here, three steps in).
  for (const int dense_from : {1 << 30, 0}) {
    CompensationJob job = seed_like_job(20001, 100);
    const CompensationResult free = compensate_with(job, dense_from);
    ASSERT_TRUE(free.succeeded()) << free.solver.message;
    job.limits.output.velocity() = 0.8 * free.axes[0].metrics.command_peak.velocity;
    const CompensationResult limited = compensate_with(job, dense_from);
    ASSERT_TRUE(limited.succeeded()) << limited.solver.message;
    ASSERT_GT(limited.solver.iterations, 10);  // the limit binds: many steps to cancel between
    int& dense = detail::structured_min_control_points();
    const int saved = dense;
    dense = dense_from;
    int steps = 0;
    const CompensationResult r = compensate(job, [&](double f) {
      // Calls after the factorization with the fraction unchanged: the active-set steps.
      steps += f == 0.3 || (dense_from > 0 && f == 0.0) ? 1 : 0;
      return steps < 4;
    });
    dense = saved;
    EXPECT_EQ(r.solver.status, SolverStatus::kCancelled) << dense_from << r.solver.message;
    EXPECT_TRUE(r.axes.empty());
  }
}

TEST(StructuredNormal, LearningStepEqualsDense) {
  // A learning step (C2 learn_from) reads H three ways: b_e^T H^-1 b_e for the gain, the mean
  // of diag H for the regularization scale, and H + lambda s I for the step itself.
  CompensationJob job = seed_like_job(20001, 100);
  const CompensationResult first = compensate_with(job, 1 << 30);
  ASSERT_TRUE(first.succeeded());
  LearningStep step;
  step.previous_control_points = first.axes[0].control_points;
  step.tracking_error.resize(first.axes[0].desired.size());
  for (Eigen::Index k = 0; k < step.tracking_error.size(); ++k)
    step.tracking_error(k) =
        1e-3 * std::sin(1e-3 * static_cast<double>(k)) + 2e-5 * std::cos(0.05 * k);
  step.noise_rms = 1e-6;
  for (const std::optional<double> regularization :
       {std::optional<double>{}, std::optional<double>{1e-3}}) {
    step.regularization = regularization;
    job.axes[0].learning = step;
    const CompensationResult dense = compensate_with(job, 1 << 30);
    const CompensationResult structured = compensate_with(job, 0);
    ASSERT_TRUE(dense.succeeded()) << dense.solver.message;
    ASSERT_TRUE(structured.succeeded()) << structured.solver.message;
    const LearningReport &a = *dense.axes[0].learning, &b = *structured.axes[0].learning;
    EXPECT_GT(a.gain, 0.5);  // the step is taken
    EXPECT_NEAR(b.gain, a.gain, 1e-9 * a.gain);
    EXPECT_NEAR(b.projected_rms, a.projected_rms, 1e-9 * a.projected_rms);
    EXPECT_LE(relative(structured.axes[0].control_points, dense.axes[0].control_points), 1e-9);
  }
}

TEST(StructuredNormal, RefusesIllConditionedBasisWithTheDenseMessage) {
  // Knots every 6 or 20 samples at 10 kHz: D H D has rcond ~1e-17 (both estimates), below
  // kMinReciprocalCondition; every 40 samples both accept it.
  const std::string expected = "axis 'x': the filtered basis is numerically rank deficient";
  for (const double spacing : {6.0, 20.0}) {
    const CompensationJob job = seed_like_job(4001, spacing);
    const CompensationResult dense = compensate_with(job, 1 << 30);
    const CompensationResult structured = compensate_with(job, 0);
    ASSERT_FALSE(dense.succeeded()) << spacing;
    ASSERT_FALSE(structured.succeeded()) << spacing;
    EXPECT_EQ(structured.solver.status, dense.solver.status);
    EXPECT_EQ(structured.solver.message, dense.solver.message);
    EXPECT_EQ(dense.solver.message.rfind(expected, 0), 0u) << dense.solver.message;
  }
  const CompensationJob job = seed_like_job(4001, 40);
  EXPECT_TRUE(compensate_with(job, 1 << 30).succeeded());
  EXPECT_TRUE(compensate_with(job, 0).succeeded());
}

TEST(StructuredNormal, CancelStopsTheFactorization) {
  const CompensationJob job = seed_like_job(200001, 100);
  int calls = 0;
  const CompensationResult r = compensate(job, [&](double f) { return ++calls < 3 || f > 0.95; });
  EXPECT_EQ(r.solver.status, SolverStatus::kCancelled) << r.solver.message;
  EXPECT_TRUE(r.axes.empty());
  EXPECT_GE(calls, 3);
}

}  // namespace
}  // namespace quell
