// End-to-end FBS on core jobs, against tests/reference/fbs_reference.json (dense numpy/scipy
// formulation of the same conventions) and against the laws the method must obey.
#include <gtest/gtest.h>

#include "quell/bspline.hpp"
#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/job.hpp"
#include "quell/plant.hpp"
#include "reference.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

using testing::reference;
using testing::to_vector;

void expect_close(double got, double expected, double rel, double abs, const std::string& what) {
  EXPECT_NEAR(got, expected, abs + rel * std::abs(expected)) << what;
}

TEST(Compensate, SeedButterflyMatchesDenseReferenceAndCutsErrorTwentyfold) {
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  const CompensationResult res = compensate(job);
  ASSERT_TRUE(res.succeeded()) << res.solver.message;
  const auto& ref = reference().at("seed_butterfly");
  ASSERT_EQ(res.axes.size(), 2u);
  for (std::size_t a = 0; a < 2; ++a) {
    const auto& ra = ref.at("axes")[a];
    const AxisMetrics& m = res.axes[a].metrics;
    const std::string axis = res.axes[a].name;
    // Issue 2: at least 20x lower RMS error than the uncompensated command on both axes.
    EXPECT_GE(m.uncompensated_rms_error / m.rms_error, 20.0) << axis;
    expect_close(m.uncompensated_rms_error, ra.at("uncompensated_rms_error"), 1e-9, 0, axis);
    expect_close(m.uncompensated_max_error, ra.at("uncompensated_max_error"), 1e-9, 0, axis);
    // The compensated error is ~1e-3 of the motion: agreement to 1e-6 relative of it.
    expect_close(m.rms_error, ra.at("rms_error"), 1e-6, 0, axis);
    expect_close(m.max_error, ra.at("max_error"), 1e-6, 0, axis);
    expect_close(m.command_peak.velocity, ra.at("command_peak").at("velocity"), 1e-7, 0, axis);
    expect_close(m.command_peak.acceleration, ra.at("command_peak").at("acceleration"), 1e-7, 0,
                 axis);
    expect_close(m.command_peak.jerk, ra.at("command_peak").at("jerk"), 1e-6, 0, axis);
    const auto idx = ref.at("sample_indices");
    for (std::size_t i = 0; i < idx.size(); ++i) {
      const int k = idx[i];
      expect_close(res.axes[a].command(k), ra.at("command_at")[i], 1e-8, 1e-9, axis);
      expect_close(res.axes[a].predicted_output(k), ra.at("predicted_at")[i], 1e-8, 1e-9, axis);
    }
    // The seed plants each have one real non-minimum-phase zero (Table 1, scipy.tf2zpk).
    EXPECT_EQ(res.axes[a].non_minimum_phase_zeros.size(), 1u) << axis;
  }
  ASSERT_TRUE(res.contour.has_value());
  const auto& rc = ref.at("contour");
  expect_close(res.contour->rms_error, rc.at("rms_error"), 1e-5, 0, "contour rms");
  expect_close(res.contour->max_error, rc.at("max_error"), 1e-5, 0, "contour max");
  expect_close(res.contour->uncompensated_rms_error, rc.at("uncompensated_rms_error"), 1e-9, 0,
               "uncompensated contour rms");
  expect_close(res.contour->uncompensated_max_error, rc.at("uncompensated_max_error"), 1e-9, 0,
               "uncompensated contour max");
}

TEST(Compensate, SmallSeedJobControlPointsMatchReference) {
  const CompensationResult res =
      compensate(testing::load_seed_job("seed_butterfly_job_small.json"));
  ASSERT_TRUE(res.succeeded());
  const auto& ref = reference().at("seed_butterfly_small");
  for (std::size_t a = 0; a < 2; ++a) {
    const Eigen::VectorXd expected = to_vector(ref.at("axes")[a].at("control_points"));
    const Eigen::VectorXd& got = res.axes[a].control_points;
    ASSERT_EQ(got.size(), expected.size());
    EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-7 * expected.cwiseAbs().maxCoeff());
  }
}

CompensationJob single_mode_job() {
  // tests/reference case "single_mode": x_d = 2 + 3 (10 tau^3 - 15 tau^4 + 6 tau^5), E = 400.
  CompensationJob job;
  job.sample_time_s = 1e-3;
  Eigen::VectorXd x(401);
  for (int k = 0; k <= 400; ++k) {
    const double t = k / 400.0;
    x(k) = 2 + 3 * (10 * std::pow(t, 3) - 15 * std::pow(t, 4) + 6 * std::pow(t, 5));
  }
  job.axes.push_back({"x", x, testing::single_mode(5, 0.05)});
  job.spline = {.degree = 3, .control_points = 12};
  return job;
}

TEST(Compensate, SingleModeNotStartingAtZeroMatchesReference) {
  const CompensationResult res = compensate(single_mode_job());
  ASSERT_TRUE(res.succeeded());
  const auto& ref = reference().at("single_mode");
  const Eigen::VectorXd p = to_vector(ref.at("control_points"));
  EXPECT_LE((res.axes[0].control_points - p).cwiseAbs().maxCoeff(), 1e-9);
  expect_close(res.axes[0].metrics.rms_error, ref.at("rms_error"), 1e-8, 0, "rms");
  expect_close(res.axes[0].metrics.max_error, ref.at("max_error"), 1e-8, 0, "max");
  EXPECT_FALSE(res.contour.has_value());  // one axis: no contour
}

TEST(Compensate, VelocityTrackingWeightMatchesReferenceEq13) {
  CompensationJob job = single_mode_job();
  job.tracking_weights[0] = 0.05;
  const CompensationResult res = compensate(job);
  ASSERT_TRUE(res.succeeded());
  const auto& ref = reference().at("tracking_weights");
  const Eigen::VectorXd p = to_vector(ref.at("control_points"));
  EXPECT_LE((res.axes[0].control_points - p).cwiseAbs().maxCoeff(), 1e-9);
  expect_close(res.axes[0].metrics.rms_error, ref.at("rms_error"), 1e-8, 0, "rms");
}

TEST(Compensate, OffsetTrajectoryGivesTheSameErrorAsShiftedToZero) {
  // The axis rests at x_d(0) and the plant maps deviations from it: shifting the whole
  // trajectory shifts the command by the same amount and leaves every error unchanged.
  CompensationJob job = testing::load_seed_job("seed_butterfly_job_small.json");
  const CompensationResult base = compensate(job);
  for (auto& axis : job.axes) axis.desired.array() += 125.0;
  const CompensationResult shifted = compensate(job);
  for (std::size_t a = 0; a < 2; ++a) {
    EXPECT_NEAR(shifted.axes[a].metrics.rms_error, base.axes[a].metrics.rms_error,
                1e-9 * base.axes[a].metrics.rms_error + 1e-12);
    EXPECT_NEAR(shifted.axes[a].metrics.uncompensated_rms_error,
                base.axes[a].metrics.uncompensated_rms_error, 1e-12);
    EXPECT_LE(
        ((shifted.axes[a].command.array() - 125.0) - base.axes[a].command.array()).abs().maxCoeff(),
        1e-9);
  }
}

TEST(Compensate, InitialConditionsHoldOnTheCommand) {
  const CompensationJob job = single_mode_job();
  const CompensationResult res = compensate(job);
  const Eigen::VectorXd& u = res.axes[0].command;
  const double ts = job.sample_time_s;
  // Command starts at the desired's position; its velocity and acceleration at t = 0 match the
  // desired's (reference z values, from one-sided differences of x_d).
  EXPECT_NEAR(u(0), 2.0, 1e-12);
  const auto z = reference().at("single_mode").at("initial_conditions_z");
  const double v0 = (-3 * u(0) + 4 * u(1) - u(2)) / (2 * ts);
  EXPECT_NEAR(v0, z[1].get<double>(), 2e-3);  // finite differences of a cubic spline, O(ts^2)
}

TEST(Compensate, NoInitialConditionsIsTheUnconstrainedLeastSquares) {
  // initial_conditions.derivatives = -1 prescribes nothing (it once read past the end of an
  // empty vector and crashed the process). Without constraints p* is the plain least-squares
  // minimum of Eq. 9, so (1) the gradient N~^T e vanishes (computed here densely from the
  // sampled basis and the plant's adjoint, not from the solver's Gramian), and (2) no
  // constrained solve (derivatives 0..2) reaches a lower error.
  CompensationJob job = single_mode_job();
  job.initial_derivatives = -1;
  const CompensationResult free = compensate(job);
  ASSERT_TRUE(free.succeeded()) << free.solver.message;
  const Eigen::VectorXd& x_d = job.axes[0].desired;
  const Eigen::VectorXd e = x_d - free.axes[0].predicted_output;
  const LinearSystem plant = discretize_zoh(to_state_space(job.axes[0].plant), job.sample_time_s);
  const SampledBasis basis = sample_basis(make_spline(job.spline, static_cast<int>(x_d.size())),
                                          static_cast<int>(x_d.size()), job.sample_time_s, 0);
  const Eigen::VectorXd gradient = basis.N().transpose_times(simulate_adjoint(plant, e));
  const Eigen::VectorXd scale =
      basis.N().transpose_times(simulate_adjoint(plant, x_d.array() - x_d(0)));
  EXPECT_LE(gradient.cwiseAbs().maxCoeff(), 1e-9 * scale.cwiseAbs().maxCoeff());
  for (int order = 0; order <= 2; ++order) {
    job.initial_derivatives = order;
    const CompensationResult constrained = compensate(job);
    ASSERT_TRUE(constrained.succeeded()) << order;
    EXPECT_LE(free.axes[0].metrics.rms_error, constrained.axes[0].metrics.rms_error * (1 + 1e-12))
        << "derivatives " << order;
  }
}

TEST(Compensate, SettleHoldExtendsTheMoveAndStillsTheAxis) {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job_small.json");
  const CompensationResult without = compensate(job);
  job.settle_s = 0.3;
  const CompensationResult with = compensate(job);
  ASSERT_TRUE(with.succeeded());
  EXPECT_EQ(with.axes[0].command.size(), 1001 + 300);
  // During the hold, the desired stays at its last value.
  EXPECT_EQ(with.axes[1].desired(1300), job.axes[1].desired(1000));
  // Residual vibration over the hold: the settle-aware command against the plain solution's
  // command held at its last value (what the axis would do if nothing came after the move).
  for (std::size_t a = 0; a < 2; ++a) {
    const AxisResult& r = with.axes[a];
    const double hold_error =
        (r.predicted_output.tail(300).array() - r.desired(1300)).abs().maxCoeff();
    Eigen::VectorXd held(1301);
    held.head(1001) = without.axes[a].command;
    held.tail(300).setConstant(without.axes[a].command(1000));
    const LinearSystem g = discretize_zoh(to_state_space(job.axes[a].plant), job.sample_time_s);
    const Eigen::VectorXd y = simulate(g, held.array() - held(0)).array() + held(0);
    const double plain_hold_error = (y.tail(300).array() - r.desired(1300)).abs().maxCoeff();
    EXPECT_LT(hold_error, plain_hold_error) << r.name;
  }
}

TEST(Compensate, UnitWeightsNurbsEqualsPlainBspline) {
  CompensationJob job = single_mode_job();
  const CompensationResult plain = compensate(job);
  job.spline.knots = uniform_clamped_knots(3, 12);
  job.spline.control_points.reset();
  job.spline.weights.assign(12, 1.0);
  const CompensationResult rational = compensate(job);
  EXPECT_LE((plain.axes[0].control_points - rational.axes[0].control_points).cwiseAbs().maxCoeff(),
            1e-10);
}

void expect_invalid(const CompensationJob& job, const std::string& field,
                    const std::string& fragment) {
  try {
    validate(job);
    ADD_FAILURE() << "accepted; expected an error on " << field;
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(ValidateJob, DefaultsOfASmallJobAreValid) {
  EXPECT_NO_THROW(validate(single_mode_job()));
}

TEST(ValidateJob, RejectsEachInvalidClassWithItsField) {
  const CompensationJob good = single_mode_job();
  CompensationJob j = good;
  j.sample_time_s = -1;
  expect_invalid(j, "sample_time_s", "> 0");
  j = good;
  j.axes.clear();
  expect_invalid(j, "axes", "at least one axis");
  j = good;
  j.axes[0].desired(17) = std::nan("");
  expect_invalid(j, "axes[0].desired[17]", "finite");
  j = good;
  j.axes.push_back({"y", Eigen::VectorXd::Zero(300), testing::single_mode(5, 0.1)});
  expect_invalid(j, "axes[1].desired", "has 300 samples but axes[0].desired has 401");
  j = good;
  j.axes[0].plant = ModalModel{{{5, -0.1, 1, 0}}};
  expect_invalid(j, "axes[0].plant.model.modes[0].damping_ratio", ">= 0");
  j = good;
  j.axes[0].plant = TransferFunctionModel{{1}, {1, -2, 5}};  // poles 1 +- 2i
  expect_invalid(j, "axes[0].plant.model", "unstable");
  j = good;
  j.axes[0].plant = DiscreteTransferFunctionModel{{0.1}, {1, -0.9}, 0.01};
  expect_invalid(j, "axes[0].plant.model.sample_time_s", "job samples at");
  j = good;
  j.spline.degree = 11;
  expect_invalid(j, "spline.degree", "from 1 to 9");
  j = good;
  j.initial_derivatives = 3;  // degree 3 allows 0..2
  expect_invalid(j, "initial_conditions.derivatives", "at most degree - 1");
  j = good;
  j.tracking_weights[1] = -1;
  expect_invalid(j, "tracking_weights.acceleration", ">= 0");
  j = good;
  j.settle_s = std::numeric_limits<double>::infinity();
  expect_invalid(j, "settle_s", "finite");
  j = good;
  j.limits.command.velocity() = -5;
  expect_invalid(j, "limits.command.velocity", "> 0");
}

}  // namespace
}  // namespace quell
