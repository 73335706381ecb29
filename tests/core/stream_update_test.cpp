// StreamingCompensator::update_plant: the model of a running stream is swapped at a window
// boundary, the plant state rebuilt from the retained command history.
#include <gtest/gtest.h>

#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/streaming.hpp"
#include "reference.hpp"
#include "test_plants.hpp"

namespace quell {
namespace {

StreamSettings seed_settings() {
  return {.sample_time_s = 1e-4,
          .degree = 5,
          .knot_spacing_samples = 100,
          .window_samples = 2000,
          .commit_samples = 1000};
}

/// Streams x in segments of 100; before the segment that starts at `update_at`, `update`
/// runs (if given).
std::vector<double> stream(StreamingCompensator& c, const Eigen::VectorXd& x, long update_at = -1,
                           const std::function<void()>& update = {}) {
  std::vector<double> command;
  for (long k = 0; k < x.size(); k += 100) {
    if (k == update_at && update) update();
    const long n = std::min<long>(100, x.size() - k);
    EXPECT_EQ(c.push(std::span<const double>(x.data() + k, n), command), SolverStatus::kOptimal)
        << c.message();
  }
  EXPECT_EQ(c.finish(command), SolverStatus::kOptimal) << c.message();
  return command;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k)
    worst = std::max(worst, std::abs(a[k] - b[k]));
  return worst;
}

/// The desired forward, then backward, `pieces` times (each piece after the first without
/// its first sample).
Eigen::VectorXd back_and_forth(const Eigen::VectorXd& x, int pieces) {
  Eigen::VectorXd out(x.size() + (pieces - 1) * (x.size() - 1));
  out.head(x.size()) = x;
  for (int i = 1; i < pieces; ++i) {
    const Eigen::VectorXd piece = i % 2 ? Eigen::VectorXd(x.reverse()) : x;
    out.segment(x.size() + (i - 1) * (x.size() - 1), x.size() - 1) = piece.tail(x.size() - 1);
  }
  return out;
}

TEST(StreamUpdate, TheSamePlantWithinTheHistoryChangesNothing) {
  // The whole stream is inside the 3 s history: the rebuilt state is the carried one (up to
  // rounding), so are the commands.
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  for (std::size_t a = 0; a < 2; ++a) {
    StreamingCompensator plain(job.axes[a].plant, seed_settings());
    const std::vector<double> expected = stream(plain, job.axes[a].desired);
    StreamingCompensator updated(job.axes[a].plant, seed_settings());
    long first = -1;
    const std::vector<double> got = stream(updated, job.axes[a].desired, 5000, [&] {
      first = updated.update_plant(job.axes[a].plant);
    });
    EXPECT_EQ(updated.model_revision(), 1);
    // The windows ran up to the commit point before the segment at 5000: 3000 + W - B...
    EXPECT_GT(first, 2000);
    EXPECT_LE(first, 5000);
    EXPECT_EQ(updated.revision_of(first - 1), 0);
    EXPECT_EQ(updated.revision_of(first), 1);
    const double scale =
        Eigen::Map<const Eigen::VectorXd>(expected.data(), expected.size()).cwiseAbs().maxCoeff();
    EXPECT_LE(max_difference(got, expected), 1e-9 * scale) << a;
  }
}

TEST(StreamUpdate, BeyondTheHistoryTheNeglectedPastIsSmall) {
  // 4 s of stream, update at 3.5 s: the plant before 0.5 s is taken in equilibrium. The seed
  // X axis' slowest mode (42.6 Hz, zeta 0.007) decays to 0.35 % over 3 s; the command moves
  // by far less than that of its size.
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  const Eigen::VectorXd x = back_and_forth(job.axes[0].desired, 4);
  StreamingCompensator plain(job.axes[0].plant, seed_settings());
  const std::vector<double> expected = stream(plain, x);
  StreamingCompensator updated(job.axes[0].plant, seed_settings());
  const std::vector<double> got =
      stream(updated, x, 35000, [&] { updated.update_plant(job.axes[0].plant); });
  const double scale =
      Eigen::Map<const Eigen::VectorXd>(expected.data(), expected.size()).cwiseAbs().maxCoeff();
  const double difference = max_difference(got, expected);
  EXPECT_LE(difference, 1e-4 * scale);
  EXPECT_GT(difference, 0.0);  // the history really was cut
  EXPECT_LE(updated.retained_values(), plain.retained_values() + 30000 / 100 + 300);
}

TEST(StreamUpdate, ANewPlantIsUsedFromTheNextWindow) {
  // Stream commanded for the nominal X plant, switched to the true one (modes 5 % faster,
  // 30 % more damped) after 0.5 s: the true plant then tracks better than without the switch.
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  ModalModel truth = testing::seed_x();
  for (Mode& m : truth.modes) {
    m.frequency_hz *= 1.05, m.damping_ratio *= 1.3;
    m.alpha *= 1.05 * 1.05, m.beta *= 1.05 * 1.05;
  }
  const LinearSystem g = discretize_zoh(to_state_space(truth), 1e-4);
  const Eigen::VectorXd& x = job.axes[0].desired;
  const auto error_after = [&](const std::vector<double>& u, long from) {
    const Eigen::Map<const Eigen::VectorXd> command(u.data(), u.size());
    const Eigen::VectorXd y = simulate(g, (command.array() - x(0)).matrix()).array() + x(0);
    return std::sqrt((x - y).tail(x.size() - from).squaredNorm() / (x.size() - from));
  };
  StreamingCompensator nominal(testing::seed_x(), seed_settings());
  const std::vector<double> stale = stream(nominal, x);
  StreamingCompensator switched(testing::seed_x(), seed_settings());
  long first = 0;
  const std::vector<double> fresh =
      stream(switched, x, 5000, [&] { first = switched.update_plant(truth); });
  // Up to the first sample of the new revision the command is the nominal one.
  for (long k = 0; k < first; ++k) ASSERT_EQ(fresh[k], stale[k]) << k;
  EXPECT_LT(error_after(fresh, first + 2000), 0.5 * error_after(stale, first + 2000));
}

TEST(StreamUpdate, BadInputIsRefusedAndChangesNothing) {
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  StreamingCompensator plain(job.axes[1].plant, seed_settings());
  const std::vector<double> expected = stream(plain, job.axes[1].desired);
  StreamingCompensator c(job.axes[1].plant, seed_settings());
  ModalModel bad = testing::seed_y();
  bad.modes[2].damping_ratio = -0.1;
  const std::vector<double> got = stream(c, job.axes[1].desired, 3000, [&] {
    try {
      c.update_plant(bad);
      ADD_FAILURE() << "an unstable plant was taken";
    } catch (const InvalidInput& e) {
      EXPECT_EQ(e.field(), "plant.model.modes[2].damping_ratio");
    }
  });
  EXPECT_EQ(c.model_revision(), 0);
  EXPECT_EQ(max_difference(got, expected), 0.0);

  StreamSettings none = seed_settings();
  none.history_s = 0;
  StreamingCompensator without(job.axes[1].plant, none);
  try {
    without.update_plant(testing::seed_y());
    ADD_FAILURE() << "no history, yet an update was taken";
  } catch (const InvalidInput& e) {
    EXPECT_EQ(e.field(), "history_s");
  }
  none.history_s = -1;
  EXPECT_THROW(StreamingCompensator(job.axes[1].plant, none), InvalidInput);
}

TEST(StreamUpdate, NoHistoryKeepsTheStreamBitIdentical) {
  // history_s = 0 (what a DDS stream without learning uses) changes no command.
  const CompensationJob job = testing::load_seed_job("seed_butterfly_job.json");
  StreamSettings none = seed_settings();
  none.history_s = 0;
  StreamingCompensator with(job.axes[0].plant, seed_settings());
  StreamingCompensator without(job.axes[0].plant, none);
  EXPECT_EQ(max_difference(stream(with, job.axes[0].desired), stream(without, job.axes[0].desired)),
            0.0);
}

}  // namespace
}  // namespace quell
