// Measured runs against the model: prediction of the measured quantity, the delay between
// command and measurement, and alignment.
#include <cmath>
#include <limits>

#include "quell/error.hpp"
#include "quell/filter.hpp"
#include "quell/learning.hpp"

namespace quell {

const char* to_string(MeasuredQuantity quantity) {
  return quantity == MeasuredQuantity::kAcceleration ? "acceleration" : "position";
}

Eigen::VectorXd predict_measurement(const PlantModel& plant, const Eigen::VectorXd& command,
                                    double sample_time_s, MeasuredQuantity quantity) {
  if (command.size() == 0) return {};
  const LinearSystem g = discretize_zoh(to_state_space(plant), sample_time_s);
  // Deviation form, as compensate(): at rest in equilibrium with command(0).
  const double u0 = command(0);
  Eigen::VectorXd y = simulate(g, command.array() - u0);
  y.array() += u0;
  if (quantity == MeasuredQuantity::kPosition) return y;
  Eigen::VectorXd a = Eigen::VectorXd::Zero(y.size());
  const double inv_ts2 = 1.0 / (sample_time_s * sample_time_s);
  for (Eigen::Index k = 1; k + 1 < y.size(); ++k) a(k) = (y(k + 1) - 2 * y(k) + y(k - 1)) * inv_ts2;
  return a;
}

Eigen::VectorXd align_measurement(const Eigen::VectorXd& measured, const Eigen::VectorXd& predicted,
                                  long delay) {
  const Eigen::Index n = measured.size();
  if (predicted.size() != n)
    throw InvalidInput("predicted", "must have as many samples as measured");
  if (delay < 0 || delay >= n) throw InvalidInput("delay_samples", "must be from 0 to samples - 1");
  Eigen::VectorXd out(n);
  out.head(n - delay) = measured.tail(n - delay);
  out.tail(delay) = predicted.tail(delay);
  return out;
}

namespace {

/// Mean squared difference of measured(k + d) and predicted(k) over the overlap.
double aligned_mse(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured, long d) {
  const Eigen::Index n = measured.size() - d;
  return (measured.segment(d, n) - predicted.head(n)).squaredNorm() / double(n);
}

}  // namespace

DelayEstimate estimate_delay(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured,
                             long max_delay) {
  const Eigen::Index n = measured.size();
  if (predicted.size() != n)
    throw InvalidInput("measured", "must have as many samples as the command");
  if (max_delay < 0) throw InvalidInput("max_delay_samples", "must be >= 0");
  if (n < max_delay + 8)
    throw InvalidInput("measured", "has " + std::to_string(n) +
                                       " samples: too few to estimate a delay of up to " +
                                       std::to_string(max_delay) + " samples");
  // Increments: a position record is dominated by its slow motion, whose autocorrelation is
  // too broad to locate a lag of a few samples.
  const Eigen::VectorXd dp = predicted.tail(n - 1) - predicted.head(n - 1);
  const Eigen::VectorXd dm = measured.tail(n - 1) - measured.head(n - 1);
  DelayEstimate best;
  best.correlation = -std::numeric_limits<double>::infinity();
  for (long d = 0; d <= max_delay; ++d) {
    const Eigen::Index len = dp.size() - d;
    const double num = dp.head(len).dot(dm.segment(d, len));
    const double den = std::sqrt(dp.head(len).squaredNorm() * dm.segment(d, len).squaredNorm());
    const double c = den > 0 ? num / den : 0.0;
    if (c > best.correlation) best = {d, c};
  }
  // The correlation peak of smooth signals is flat over a few samples: settle it by the
  // squared error of the aligned records around the peak.
  long pick = best.samples;
  double pick_mse = aligned_mse(predicted, measured, pick);
  for (long d = std::max(0L, best.samples - 2); d <= std::min(max_delay, best.samples + 2); ++d) {
    const double mse = aligned_mse(predicted, measured, d);
    if (mse < pick_mse) pick = d, pick_mse = mse;
  }
  if (pick != best.samples) {
    const Eigen::Index len = dp.size() - pick;
    const double den = std::sqrt(dp.head(len).squaredNorm() * dm.segment(pick, len).squaredNorm());
    best = {pick, den > 0 ? dp.head(len).dot(dm.segment(pick, len)) / den : 0.0};
  }
  return best;
}

}  // namespace quell
