// Learning from a measured run (issue 16): model update and iterative learning on the seed job
// with the patent limits, the model = Table 1, the truth = Table 1 with every frequency x0.95
// or x1.05 and every damping x0.7 or x1.3. The bounds come from
// tests/reference/learning_reference.py (an independent numpy/scipy FBS with the TRUE plant).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "learning_series.hpp"
#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/job.hpp"
#include "quell/learning.hpp"
#include "quell/metrics.hpp"
#include "reference.hpp"

namespace quell {
namespace {

using testing::run_on_machine;
using testing::true_error;

const nlohmann::json& learning_reference() {
  static const nlohmann::json ref =
      testing::read_json(std::string(QUELL_REFERENCE_DIR) + "/learning_reference.json");
  return ref;
}

CompensationJob seed_job_with_patent_limits() {
  CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  job.limits.command.velocity() = 100.0;
  job.limits.command.acceleration() = 8000.0;
  return job;
}

void expect_within_limits(const CompensationResult& r, const Limits& limits) {
  for (const AxisResult& a : r.axes) {
    if (const auto& v = limits.command.by_order[0]) {
      EXPECT_LE(a.metrics.command_peak.velocity, *v * (1 + 1e-6)) << a.name;
    }
    if (const auto& acc = limits.command.by_order[1]) {
      EXPECT_LE(a.metrics.command_peak.acceleration, *acc * (1 + 1e-6)) << a.name;
    }
  }
}

struct Corner {
  int index;
  double noise;  // mm RMS
};

std::string corner_name(const ::testing::TestParamInfo<Corner>& info) {
  const auto& c = learning_reference().at("corners").at(info.param.index);
  char buf[64];
  std::snprintf(buf, sizeof buf, "f%03d_z%03d_noise%s",
                static_cast<int>(std::lround(c.at("frequency_scale").get<double>() * 100)),
                static_cast<int>(std::lround(c.at("damping_scale").get<double>() * 100)),
                info.param.noise > 0 ? "1um" : "0");
  return buf;
}

class LearningCorner : public ::testing::TestWithParam<Corner> {
 protected:
  const nlohmann::json& corner() const {
    return learning_reference().at("corners").at(GetParam().index);
  }
  ModalModel truth(std::size_t axis) const {
    return testing::modal_from(corner().at("axes").at(axis).at("truth"));
  }
  double true_fbs(std::size_t axis) const {
    return corner().at("axes").at(axis).at("true_fbs_rms").get<double>();
  }
};

// One measured run of the nominal command refines each axis' model; FBS on the refined model
// comes within 1.5x of FBS on the true plant.
TEST_P(LearningCorner, ModelUpdateAfterOneRunIsWithinOneAndAHalfOfTrueModel) {
  const CompensationJob job = seed_job_with_patent_limits();
  const CompensationResult run0 = compensate(job);
  ASSERT_TRUE(run0.succeeded()) << run0.solver.message;
  std::mt19937_64 rng(1234 + GetParam().index);
  CompensationJob updated = job;
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const Eigen::VectorXd measured =
        run_on_machine(truth(a), run0.axes[a].command, job.sample_time_s, GetParam().noise, rng);
    const ModelRefinement m = refine_modal_model(std::get<ModalModel>(job.axes[a].plant),
                                                 run0.axes[a].command, measured, job.sample_time_s);
    EXPECT_EQ(m.delay.samples, 0) << job.axes[a].name;
    EXPECT_LT(m.after.rms, 0.05 * m.before.rms) << job.axes[a].name << ": " << m.message;
    if (GetParam().noise > 0) {  // the residual is the noise: nothing of the model is left
      EXPECT_NEAR(m.after.rms, GetParam().noise, 0.05 * GetParam().noise);
    }
    EXPECT_NEAR(m.noise_rms, GetParam().noise, 0.05 * GetParam().noise + 1e-6);
    updated.axes[a].plant = m.model;
  }
  const CompensationResult run1 = compensate(updated);
  ASSERT_TRUE(run1.succeeded()) << run1.solver.message;
  expect_within_limits(run1, updated.limits);
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    const double before = true_error(truth(a), run0.axes[a], job.sample_time_s);
    const double after = true_error(truth(a), run1.axes[a], job.sample_time_s);
    RecordProperty(job.axes[a].name + "_um", std::to_string(after * 1e3));
    EXPECT_LE(after, 1.5 * true_fbs(a))
        << job.axes[a].name << ": " << before * 1e3 << " um -> " << after * 1e3
        << " um; true-plant FBS " << true_fbs(a) * 1e3 << " um";
  }
}

// A learning series: each run learns from the measurement of the one before (model update and
// the control-point correction together). No run is worse than the one before; within 5 runs
// the error is within 1.2x of true-plant FBS without noise and 1.5x with 1 um noise.
TEST_P(LearningCorner, IterativeLearningConvergesMonotonically) {
  const CompensationJob job = seed_job_with_patent_limits();
  const std::vector<ModalModel> truths{truth(0), truth(1)};
  const std::vector<testing::SeriesRun> series =
      testing::learning_series(job, truths, GetParam().noise, 99 + GetParam().index, 5);
  ASSERT_EQ(series.size(), 6u);
  for (std::size_t k = 1; k < series.size(); ++k) {
    ASSERT_TRUE(series[k].result.succeeded())
        << "run " << k << ": " << series[k].result.solver.message;
    expect_within_limits(series[k].result, job.limits);
    for (std::size_t a = 0; a < job.axes.size(); ++a) {
      ASSERT_TRUE(series[k].result.axes[a].learning.has_value());
      // Not worse, at a resolution of 0.2 %: noise-free runs decrease or repeat to rounding;
      // with 1 um noise a converged series wanders by up to 0.1 % (a step made for the
      // model's fixed point, which is not quite the truth's), while the RMS that one run can
      // measure has a spread of about 0.6 % from the noise alone.
      EXPECT_LE(series[k].true_rms[a], series[k - 1].true_rms[a] * (1 + 2e-3))
          << job.axes[a].name << ": run " << k << " is worse than run " << k - 1 << " (gain "
          << series[k].result.axes[a].learning->gain << ", model: " << series[k].model_note[a]
          << ")";
    }
  }
  for (std::size_t a = 0; a < job.axes.size(); ++a) {
    std::string text;
    for (const testing::SeriesRun& run : series)
      text += std::to_string(run.true_rms[a] * 1e3) + " ";
    RecordProperty(job.axes[a].name + "_series_um", text);
    const double bound = (GetParam().noise > 0 ? 1.5 : 1.2) * true_fbs(a);
    EXPECT_LE(series.back().true_rms[a], bound)
        << job.axes[a].name << ": series (um) " << text << "; true-plant FBS " << true_fbs(a) * 1e3
        << " um";
  }
}

INSTANTIATE_TEST_SUITE_P(TrueModelCorners, LearningCorner,
                         ::testing::Values(Corner{0, 0}, Corner{1, 0}, Corner{2, 0}, Corner{3, 0},
                                           Corner{0, 1e-3}, Corner{1, 1e-3}, Corner{2, 1e-3},
                                           Corner{3, 1e-3}),
                         corner_name);

// Corner 0's truth, X axis, as a short fixture for the single-feature tests below.
struct SeedRun {
  CompensationJob job = seed_job_with_patent_limits();
  CompensationResult result = compensate(job);
  ModalModel model = std::get<ModalModel>(job.axes[0].plant);
  ModalModel truth =
      testing::modal_from(learning_reference().at("corners").at(0).at("axes").at(0).at("truth"));
  const Eigen::VectorXd& command() const { return result.axes[0].command; }
};

/// FBS on `model` for the seed's X axis, run on corner 0's truth, within 1.5x of FBS computed
/// with that truth (learning_reference.py).
void expect_x_within_1_5_of_true_fbs(const SeedRun& s, const ModalModel& model) {
  CompensationJob updated = s.job;
  updated.axes[0].plant = model;
  const CompensationResult r = compensate(updated);
  ASSERT_TRUE(r.succeeded());
  const double bound =
      1.5 *
      learning_reference().at("corners").at(0).at("axes").at(0).at("true_fbs_rms").get<double>();
  EXPECT_LE(true_error(s.truth, r.axes[0], s.job.sample_time_s), bound);
}

/// The measurement of a late sensor: the value for command sample k is y(k - delay).
Eigen::VectorXd delayed_by(const Eigen::VectorXd& y, long delay) {
  Eigen::VectorXd out(y.size());
  out.head(delay).setConstant(y(0));
  out.tail(y.size() - delay) = y.head(y.size() - delay);
  return out;
}

TEST(Learning, EstimatesAndAlignsAMeasurementDelay) {
  const SeedRun s;
  const Eigen::VectorXd y =
      predict_measurement(s.truth, s.command(), s.job.sample_time_s, MeasuredQuantity::kPosition);
  constexpr long kDelay = 7;  // the measured value for command sample k is y(k - 7)
  const Eigen::VectorXd delayed = delayed_by(y, kDelay);
  // Against the model that made the data, the correlation finds the delay and the fit keeps it.
  const ModelRefinement m = refine_modal_model(s.truth, s.command(), delayed, s.job.sample_time_s);
  EXPECT_TRUE(m.delay_estimated);
  EXPECT_EQ(m.correlated_delay_samples, kDelay);
  EXPECT_EQ(m.delay.samples, kDelay) << m.message;
  EXPECT_GT(m.delay.correlation, 0.99);

  // Against a model 5 % / 30 % off, a model error looks like a delay (the correlation's peak
  // moves by 2-3 ms on the seed axes) and a delay can be absorbed by the model: the estimate
  // is only kept where the fit needs it, and the message says to give the latency.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1e-3);
  Eigen::VectorXd noisy = delayed;
  for (Eigen::Index k = 0; k < noisy.size(); ++k) noisy(k) += n(rng);
  const ModelRefinement guessed =
      refine_modal_model(s.model, s.command(), noisy, s.job.sample_time_s);
  if (guessed.delay.samples != kDelay) {
    EXPECT_NE(guessed.message.find("give delay_samples"), std::string::npos) << guessed.message;
  }
  // Given the latency, the refinement from the noisy, delayed run of the nominal command is as
  // good as without delay: FBS on the refined model within 1.5x of FBS on the true plant.
  RefineOptions known;
  known.delay_samples = kDelay;
  const ModelRefinement m3 =
      refine_modal_model(s.model, s.command(), noisy, s.job.sample_time_s, known);
  EXPECT_EQ(m3.delay.samples, kDelay);
  EXPECT_NEAR(m3.after.rms, 1e-3, 1e-4);  // aligned, only the noise is left
  expect_x_within_1_5_of_true_fbs(s, m3.model);
}

// A machine whose static gain the model cannot follow (0.2 % high, e.g. an encoder scale; the
// refinement keeps the model's static gain) and whose measurement is 2 samples late (given):
// the missed gain is not taken for noise, and learning corrects the tracking error that the
// model cannot explain.
TEST(Learning, AGainErrorIsLearnedNotTakenForNoise) {
  const SeedRun s;
  ModalModel machine = s.model;
  for (Mode& mode : machine.modes) mode.alpha *= 1.002, mode.beta *= 1.002;
  const Eigen::VectorXd y =
      predict_measurement(machine, s.command(), s.job.sample_time_s, MeasuredQuantity::kPosition);
  constexpr long kDelay = 2;
  Eigen::VectorXd measured = delayed_by(y, kDelay);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 1e-4);
  for (Eigen::Index k = 0; k < measured.size(); ++k) measured(k) += n(rng);
  RefineOptions known;  // the latency is known: a model error can hide it from the estimate
  known.delay_samples = kDelay;
  const ModelRefinement m =
      refine_modal_model(s.model, s.command(), measured, s.job.sample_time_s, known);
  EXPECT_EQ(m.delay.samples, kDelay) << m.message;
  EXPECT_GT(m.after.rms, 2 * m.noise_rms);  // part of the gain error stays in the residual ...
  EXPECT_NEAR(m.noise_rms, 1e-4, 1e-5);     // ... and is not counted as noise
  LearningStep step;
  step.previous_control_points = s.result.axes[0].control_points;
  const Eigen::VectorXd predicted =
      predict_measurement(m.model, s.command(), s.job.sample_time_s, MeasuredQuantity::kPosition);
  step.tracking_error =
      s.result.axes[0].desired - align_measurement(measured, predicted, m.delay.samples);
  step.noise_rms = m.noise_rms;
  CompensationJob next = s.job;
  next.axes.resize(1);
  next.axes[0].plant = m.model;
  next.axes[0].learning = step;
  const CompensationResult r = compensate(next);
  ASSERT_TRUE(r.succeeded());
  EXPECT_GT(r.axes[0].learning->gain, 0.99);
  const double before = testing::true_error(machine, s.result.axes[0], s.job.sample_time_s);
  const double after = testing::true_error(machine, r.axes[0], s.job.sample_time_s);
  // FBS's own floor on this job: fbs_reference.py's X figure for Table 1 (the machine differs
  // only by its 0.2 % gain).
  const double floor =
      testing::reference().at("seed_butterfly").at("axes").at(0).at("rms_error").get<double>();
  EXPECT_LT(after, 0.3 * before) << before * 1e3 << " um -> " << after * 1e3 << " um";
  EXPECT_LT(after, 1.1 * floor) << after * 1e3 << " um against FBS's floor " << floor * 1e3;
}

TEST(Learning, RefinesFromAnAccelerationMeasurement) {
  const SeedRun s;
  const Eigen::VectorXd a = predict_measurement(s.truth, s.command(), s.job.sample_time_s,
                                                MeasuredQuantity::kAcceleration);
  RefineOptions o;
  o.quantity = MeasuredQuantity::kAcceleration;
  const ModelRefinement m = refine_modal_model(s.model, s.command(), a, s.job.sample_time_s, o);
  EXPECT_LT(m.after.relative, 1e-3) << m.message;
  expect_x_within_1_5_of_true_fbs(s, m.model);
}

TEST(Learning, StartsMidMotionWhenAskedToEstimateTheInitialState) {
  const SeedRun s;
  const Eigen::VectorXd y =
      predict_measurement(s.truth, s.command(), s.job.sample_time_s, MeasuredQuantity::kPosition);
  // A window from the middle of the run: the axis is moving when it starts.
  const Eigen::Index from = 3000, len = 5000;
  RefineOptions o;
  o.estimate_initial_state = true;
  o.delay_samples = 0;
  const ModelRefinement m = refine_modal_model(s.model, s.command().segment(from, len),
                                               y.segment(from, len), s.job.sample_time_s, o);
  EXPECT_LT(m.after.rms, 1e-3 * m.before.rms) << m.message;
}

// Limits that bind on the seed path (v 60 mm/s, a 2000 mm/s^2) hold on the learned command too.
TEST(Learning, LimitsHoldOnTheLearnedCommand) {
  SeedRun s;
  s.job.limits.command.velocity() = 60.0;
  s.job.limits.command.acceleration() = 2000.0;
  s.result = compensate(s.job);
  ASSERT_TRUE(s.result.succeeded()) << s.result.solver.message;
  CompensationJob next = s.job;
  for (std::size_t a = 0; a < 2; ++a) {
    const ModalModel truth =
        testing::modal_from(learning_reference().at("corners").at(0).at("axes").at(a).at("truth"));
    const Eigen::VectorXd& cmd = s.result.axes[a].command;
    const Eigen::VectorXd y =
        predict_measurement(truth, cmd, s.job.sample_time_s, MeasuredQuantity::kPosition);
    LearningStep step;
    step.previous_control_points = s.result.axes[a].control_points;
    step.tracking_error = s.result.axes[a].desired - y;
    step.gain = 1.0;
    next.axes[a].learning = step;
  }
  const CompensationResult r = compensate(next);
  ASSERT_TRUE(r.succeeded()) << r.solver.message;
  expect_within_limits(r, next.limits);
  double closest = 0;  // the limits must bind somewhere, or the test shows nothing
  for (const AxisResult& a : r.axes) {
    closest = std::max({closest, a.metrics.command_peak.velocity / 60.0,
                        a.metrics.command_peak.acceleration / 2000.0});
    EXPECT_DOUBLE_EQ(a.learning->gain, 1.0);
  }
  EXPECT_GT(closest, 0.999);
}

// The automatic gain: an error that is only noise gives a small step, a real error a full one.
TEST(Learning, GainShrinksAStepMadeOfNoise) {
  SeedRun s;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 1e-3);
  CompensationJob next = s.job;
  next.axes.resize(1);
  LearningStep step;
  step.previous_control_points = s.result.axes[0].control_points;
  step.tracking_error = Eigen::VectorXd::NullaryExpr(s.command().size(), [&] { return n(rng); });
  step.noise_rms = 1e-3;
  next.axes[0].learning = step;
  const CompensationResult noise_only = compensate(next);
  ASSERT_TRUE(noise_only.succeeded());
  EXPECT_LT(noise_only.axes[0].learning->gain, 0.5);

  const Eigen::VectorXd y =
      predict_measurement(s.truth, s.command(), s.job.sample_time_s, MeasuredQuantity::kPosition);
  next.axes[0].learning->tracking_error = s.result.axes[0].desired - y;
  const CompensationResult real = compensate(next);
  ASSERT_TRUE(real.succeeded());
  EXPECT_GT(real.axes[0].learning->gain, 0.99);
}

TEST(Learning, RefusesBadRunsByField) {
  const SeedRun s;
  const Eigen::VectorXd y =
      predict_measurement(s.truth, s.command(), s.job.sample_time_s, MeasuredQuantity::kPosition);
  const auto field_of = [&](const Eigen::VectorXd& cmd, const Eigen::VectorXd& meas,
                            RefineOptions o = {}) -> std::string {
    try {
      refine_modal_model(s.model, cmd, meas, s.job.sample_time_s, o);
    } catch (const InvalidInput& e) {
      return e.field();
    }
    return "(accepted)";
  };
  EXPECT_EQ(field_of(s.command(), y.head(y.size() - 1)), "measured");
  Eigen::VectorXd nan = y;
  nan(17) = std::nan("");
  EXPECT_EQ(field_of(s.command(), nan), "measured[17]");
  RefineOptions far;
  far.delay_samples = y.size();
  EXPECT_EQ(field_of(s.command(), y, far), "delay_samples");

  CompensationJob next = s.job;
  LearningStep step;
  step.previous_control_points = s.result.axes[0].control_points.head(10);
  step.tracking_error = s.result.axes[0].desired - y;
  next.axes[0].learning = step;
  try {
    compensate(next);
    ADD_FAILURE() << "accepted control points of the wrong size";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "axes[0].learning.previous_control_points");
  }
  next.axes[0].learning->previous_control_points = s.result.axes[0].control_points;
  next.lookahead = {LookaheadMode::kLimited, 2000, 1000};
  try {
    compensate(next);
    ADD_FAILURE() << "accepted learning with limited look-ahead";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "lookahead.mode");
  }
}

}  // namespace
}  // namespace quell
