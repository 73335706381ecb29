// Online learning on a stream: the seed path back and forth for 10 s, commanded with the
// Table 1 model while a plant 5 % off in every frequency and 30 % in every damping executes
// it; the measured output comes back one segment late and refines the model. Reference
// figures (the limited look-ahead run with the TRUE plant, last second) come from
// tests/reference/stream_learning_reference.py, an independent dense numpy/scipy script.
#include <chrono>
#include <random>

#include <gtest/gtest.h>

#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/online_learning.hpp"
#include "quell/streaming.hpp"
#include "reference.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

constexpr double kTs = 1e-4;
constexpr long kSegment = 100;
constexpr long kLastSecond = 10000;
constexpr long kFitSamples = 20000;

/// What measurement noise leaves of the last second's error at best: a least-squares fit of p
/// parameters to N samples with noise sigma predicts its data with an RMS error of
/// sigma sqrt(p / N) (the projection of the noise onto the p-dimensional model); FBS inverts
/// the model, so that error becomes tracking error. p: four per mode (frequency, damping,
/// alpha, beta) and two for its free response from the window's unknown initial state.
double noise_floor(double sigma, std::size_t modes) {
  return sigma * std::sqrt(6.0 * static_cast<double>(modes) / kFitSamples);
}

StreamSettings stream_settings() {
  StreamSettings s{.sample_time_s = kTs,
                   .degree = 5,
                   .knot_spacing_samples = 100,
                   .window_samples = 2000,
                   .commit_samples = 1000};
  s.limits.command.velocity() = 100.0;
  s.limits.command.acceleration() = 8000.0;
  return s;
}

/// The desired forward, then time-reversed, five times: 10001 + 9 * 10000 samples.
Eigen::VectorXd back_and_forth(const Eigen::VectorXd& x) {
  const long n = x.size();
  Eigen::VectorXd out(n + 9 * (n - 1));
  out.head(n) = x;
  for (int i = 1; i < 10; ++i) {
    const Eigen::VectorXd piece = i % 2 ? Eigen::VectorXd(x.reverse()) : x;
    out.segment(n + (i - 1) * (n - 1), n - 1) = piece.tail(n - 1);
  }
  return out;
}

/// Table 1 with every frequency x f, damping x d, residues x f^2 (same static gain).
ModalModel corner(ModalModel m, double f, double d) {
  for (Mode& mode : m.modes) {
    mode.frequency_hz *= f, mode.damping_ratio *= d;
    mode.alpha *= f * f, mode.beta *= f * f;
  }
  return m;
}

/// The true plant, executing the command sample by sample (deviation form from rest at u0).
class TruePlant {
 public:
  explicit TruePlant(const ModalModel& m)
      : g_(discretize_zoh(to_state_space(m), kTs)), x_(Eigen::VectorXd::Zero(g_.order())) {}
  double step(double u) {
    if (first_) u0_ = u, first_ = false;
    const double y = u0_ + g_.C.dot(x_) + g_.D * (u - u0_);
    x_ = g_.A * x_ + g_.B * (u - u0_);
    return y;
  }

 private:
  LinearSystem g_;
  Eigen::VectorXd x_;
  double u0_ = 0;
  bool first_ = true;
};

struct StreamRun {
  std::vector<double> command, truth;
  int revision = 0, last_sample_revision = 0, proposals = 0, fits = 0;
  double fit_ms = 0;  ///< wall time in run_fit, all fits
};

/// Streams x commanded with `model`; with `learn`, the learner refines it from the true
/// plant's measured output (noise `noise_std`), fed back one segment late.
StreamRun run_stream(const Eigen::VectorXd& x, const ModalModel& model, const ModalModel& truth,
                     bool learn, double noise_std, unsigned seed) {
  StreamingCompensator stream(model, stream_settings());
  // Fits on the latest 2 s every 2 s (4 fits per 10 s stream): refine_modal_model costs
  // about 1 s of CPU per fit of 2 s here, and the models have converged after 2-3 fits.
  OnlineModelLearner learner(
      model, {.sample_time_s = kTs, .window_samples = kFitSamples, .refit_samples = kFitSamples});
  TruePlant plant(truth);
  std::mt19937_64 random(seed);
  std::normal_distribution<double> noise(0.0, noise_std);
  StreamRun run;
  std::vector<double> pending;  // the previous segment's measurement
  long pending_first = 0;
  const auto take = [&](std::vector<double>& fresh) {
    const long first = static_cast<long>(run.command.size());
    std::vector<double> measured;
    for (const double u : fresh) {
      run.truth.push_back(plant.step(u));
      measured.push_back(run.truth.back() + (noise_std > 0 ? noise(random) : 0.0));
    }
    run.command.insert(run.command.end(), fresh.begin(), fresh.end());
    if (!learn) return;
    learner.add_command(fresh);
    if (!pending.empty()) learner.add_measurement(pending_first, pending);
    pending = std::move(measured), pending_first = first;
    if (learner.fit_due()) {
      const FitRequest request = learner.next_fit();
      const auto start = std::chrono::steady_clock::now();
      const ModelRefinement refined = OnlineModelLearner::run_fit(request);
      run.fit_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      if (const auto better = learner.finish_fit(refined))
        stream.update_plant(*better);  // at the segment boundary: before the next push
    }
  };
  std::vector<double> fresh;
  for (long k = 0; k < x.size(); k += kSegment) {
    const long n = std::min(kSegment, x.size() - k);
    fresh.clear();
    EXPECT_EQ(stream.push(std::span<const double>(x.data() + k, n), fresh), SolverStatus::kOptimal)
        << stream.message();
    take(fresh);
  }
  fresh.clear();
  EXPECT_EQ(stream.finish(fresh), SolverStatus::kOptimal) << stream.message();
  take(fresh);
  run.revision = stream.model_revision();
  run.last_sample_revision = stream.revision_of(x.size() - 1);
  run.proposals = learner.proposals();
  run.fits = learner.fits();
  return run;
}

double last_second_rms(const Eigen::VectorXd& x, const std::vector<double>& truth) {
  double sum = 0;
  for (long k = x.size() - kLastSecond; k < x.size(); ++k)
    sum += (x(k) - truth[k]) * (x(k) - truth[k]);
  return std::sqrt(sum / kLastSecond);
}

/// Peak finite-difference velocity and acceleration of the command. A difference quotient is
/// the spline's derivative somewhere between the samples, so it may exceed the limit held at
/// the samples by (jerk) x Ts: ~20 mm/s^2 here.
std::pair<double, double> peaks(const std::vector<double>& u) {
  double v = 0, a = 0;
  for (std::size_t k = 1; k + 1 < u.size(); ++k) {
    v = std::max(v, std::abs(u[k + 1] - u[k]) / kTs);
    a = std::max(a, std::abs(u[k + 1] - 2 * u[k] + u[k - 1]) / (kTs * kTs));
  }
  return {v, a};
}

const nlohmann::json& stream_reference() {
  static const nlohmann::json ref =
      testing::read_json(std::string(QUELL_REFERENCE_DIR) + "/stream_learning_reference.json");
  return ref;
}

struct Case {
  double frequency_factor, damping_factor, noise_std;
};

class OnlineLearningStream : public ::testing::TestWithParam<Case> {};

TEST_P(OnlineLearningStream, ComesWithinTwiceTheTruePlantsLookahead) {
  const Case c = GetParam();
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  const nlohmann::json* reference = nullptr;
  for (const auto& entry : stream_reference().at("corners"))
    if (entry.at("frequency_factor") == c.frequency_factor &&
        entry.at("damping_factor") == c.damping_factor)
      reference = &entry;
  ASSERT_NE(reference, nullptr);
  for (std::size_t a = 0; a < 2; ++a) {
    const ModalModel nominal = std::get<ModalModel>(job.axes[a].plant);
    const ModalModel truth = corner(nominal, c.frequency_factor, c.damping_factor);
    const Eigen::VectorXd x = back_and_forth(job.axes[a].desired);
    ASSERT_EQ(x.size(), 100001);
    const nlohmann::json& ref = reference->at("axes")[a];
    // The limited look-ahead with the true plant: this stream against the script's.
    const StreamRun ideal = run_stream(x, truth, truth, false, 0, 0);
    const double ideal_rms = last_second_rms(x, ideal.truth);
    const double script_rms = ref.at("true_model").at("last_second_rms_error").get<double>();
    EXPECT_NEAR(ideal_rms, script_rms, 0.01 * script_rms) << "axis " << a;
    // Learning from the machine.
    const StreamRun learned = run_stream(x, nominal, truth, true, c.noise_std, 17 + a);
    const double learned_rms = last_second_rms(x, learned.truth);
    const double nominal_rms = ref.at("nominal_model").at("last_second_rms_error").get<double>();
    std::printf(
        "f x%.2f d x%.1f noise %g axis %zu: last second %.4g mm learned, %.4g mm true "
        "plant (script %.4g), %.4g nominal; %d of %d fits applied (%.0f ms)\n",
        c.frequency_factor, c.damping_factor, c.noise_std, a, learned_rms, ideal_rms, script_rms,
        nominal_rms, learned.proposals, learned.fits, learned.fit_ms);
    // Noise-free: within 2x of the limited look-ahead with the true plant. With noise the
    // true plant's figure (0.5-1.3 nm on most corners) is below what 1 um of noise lets any
    // fit of a 2 s window resolve (noise_floor: 35 nm), so the bound is 2x the larger of both.
    const double bound = 2 * std::max(script_rms, noise_floor(c.noise_std, nominal.modes.size()));
    EXPECT_LE(learned_rms, bound) << "axis " << a;
    EXPECT_LT(learned_rms, nominal_rms) << "axis " << a;  // better than without learning
    EXPECT_GE(learned.revision, 1) << "axis " << a;
    EXPECT_EQ(learned.last_sample_revision, learned.revision) << "axis " << a;
    ASSERT_EQ(learned.command.size(), static_cast<std::size_t>(x.size()));
    const auto [v, acc] = peaks(learned.command);
    // At a velocity peak between two samples the quotient exceeds the samples' value by at
    // most |jerk| Ts^2 / 8 (~2.5e-4 mm/s for jerks up to 2e5 mm/s^3).
    EXPECT_LE(v, 100.0 + 1e-3) << "axis " << a;
    EXPECT_LE(acc, 8000.0 + 25.0) << "axis " << a;
  }
}

INSTANTIATE_TEST_SUITE_P(Corners, OnlineLearningStream,
                         ::testing::Values(Case{0.95, 0.7, 0}, Case{0.95, 1.3, 0},
                                           Case{1.05, 0.7, 0}, Case{1.05, 1.3, 0},
                                           Case{0.95, 0.7, 1e-3}, Case{0.95, 1.3, 1e-3},
                                           Case{1.05, 0.7, 1e-3}, Case{1.05, 1.3, 1e-3}),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           const Case& c = param_info.param;
                           return std::string(c.frequency_factor < 1 ? "f095" : "f105") +
                                  (c.damping_factor < 1 ? "_d07" : "_d13") +
                                  (c.noise_std > 0 ? "_noisy" : "_exact");
                         });

TEST(OnlineLearner, RefusesBadMeasurementsAndChangesNothing) {
  OnlineModelLearner learner(testing::seed_x(), {.sample_time_s = kTs});
  const std::vector<double> command(500, 1.0);
  learner.add_command(command);
  const std::vector<double> measured(200, 1.0);
  learner.add_measurement(0, measured);
  const auto refused = [&](long first, const std::vector<double>& m, const std::string& field) {
    try {
      learner.add_measurement(first, m);
      ADD_FAILURE() << "taken: " << field;
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.field(), field);
    }
    EXPECT_EQ(learner.measured_samples(), 200);
  };
  refused(100, measured, "first_sample");  // overlaps what came
  refused(400, measured, "first_sample");  // beyond the command sent
  std::vector<double> bad(50, 1.0);
  bad[17] = std::nan("");
  refused(200, bad, "measured[17]");
  EXPECT_THROW(OnlineModelLearner(testing::seed_x(), {.sample_time_s = kTs, .refit_samples = 10}),
               InvalidInput);
}

TEST(OnlineLearner, MemoryStaysBounded) {
  OnlineModelLearner bounded(testing::seed_x(), {.sample_time_s = kTs});
  const std::vector<double> chunk(1000, 0.5);
  for (int i = 0; i < 200; ++i) {  // 20 s of command, measurements for the first 10 s only
    bounded.add_command(chunk);
    if (i < 100) bounded.add_measurement(i * 1000L, chunk);
  }
  // A window (3 s) of measurements, up to three of command, plus the compaction step
  // (refit_samples) of each.
  EXPECT_LE(bounded.retained_values(), 30000u + 90000u + 2 * 10000u);
}

}  // namespace
}  // namespace quell

namespace quell {
namespace {

// Measurements that lag the command by more than a window (a loaded service, a slow
// network): the window a fit gets must still pair each measured sample with its own command
// (it read memory before the command kept, found by this test). The command kept is two
// windows (60000 samples) plus up to one compaction step (10000), so these lags still leave
// windows above the first fit's 20000 samples.
TEST(OnlineLearner, AFitPairsEachMeasuredSampleWithItsOwnCommandWhenMeasurementsLag) {
  for (const long lag : {36000L, 45000L}) {
    SCOPED_TRACE("lag " + std::to_string(lag));
    OnlineModelLearner learner(testing::seed_x(), {.sample_time_s = kTs});
    std::vector<double> chunk(1000);
    int fits = 0;
    for (long k = 0; k < 120; ++k) {
      for (long i = 0; i < 1000; ++i) chunk[static_cast<std::size_t>(i)] = double(k * 1000 + i);
      learner.add_command(chunk);
      const long first = k * 1000 - lag;
      if (first < 0) continue;
      for (long i = 0; i < 1000; ++i) chunk[static_cast<std::size_t>(i)] = double(first + i);
      learner.add_measurement(first, chunk);
      if (!learner.fit_due()) continue;
      const FitRequest r = learner.next_fit();
      ++fits;
      ASSERT_EQ(r.command.size(), r.measured.size());
      for (long i = 0; i < r.command.size(); ++i)
        ASSERT_EQ(r.command(i), double(r.first_sample + i)) << "window sample " << i;
      ASSERT_EQ(r.measured(0), double(r.first_sample));
      learner.abandon_fit();
    }
    EXPECT_GT(fits, 0);
  }
}

}  // namespace
}  // namespace quell
