// The S-curve option: a moving average of K samples on every axis (path_planner.hpp).
#include <algorithm>
#include <cmath>

#include "path_segments.hpp"

namespace quell::detail {

void smooth_s_curve(const Toolpath& path, const MachineKinematics& machine, PlannedToolpath& plan) {
  const double ts = machine.sample_time_s;
  int k_samples = 1;
  for (int i = 0; i < kToolpathAxes; ++i) {
    if (!path.axis_used[i]) continue;
    const AxisKinematics& axis = machine.axes[i];
    // |third difference| <= 2 a Ts^2 / K after the average, so jerk <= 2 a / (K Ts) <= j.
    const double needed = std::ceil(2 * axis.acceleration / (*axis.jerk * ts) - 1e-9);
    k_samples = std::max(k_samples, static_cast<int>(needed));
  }
  if (k_samples % 2 == 0) ++k_samples;  // odd: the delay (K - 1) / 2 is whole samples
  plan.smoothing_samples = k_samples;
  if (k_samples == 1) return;
  const Eigen::Index n = static_cast<Eigen::Index>(plan.samples());
  const Eigen::Index out = n + k_samples - 1;
  if (static_cast<std::size_t>(out) > machine.max_samples) {
    throw TooManySamples("", "the S-curve makes " + std::to_string(out) + " samples; at most " +
                                 std::to_string(machine.max_samples) + " are accepted");
  }
  const auto average = [&](const Eigen::VectorXd& x) {
    // Prefix sums over x padded with K - 1 copies of each end.
    Eigen::VectorXd padded(n + 2 * (k_samples - 1));
    padded.head(k_samples - 1).setConstant(x(0));
    padded.segment(k_samples - 1, n) = x;
    padded.tail(k_samples - 1).setConstant(x(n - 1));
    Eigen::VectorXd y(out);
    double sum = padded.head(k_samples).sum();
    for (Eigen::Index j = 0; j < out; ++j) {
      y(j) = sum / k_samples;
      if (j + k_samples < padded.size()) sum += padded(j + k_samples) - padded(j);
    }
    return y;
  };
  const Eigen::Index delay = (k_samples - 1) / 2;
  std::array<Eigen::VectorXd, kToolpathAxes> smoothed;
  for (int i = 0; i < kToolpathAxes; ++i) smoothed[i] = average(plan.position[i]);
  double deviation = 0;
  for (Eigen::Index j = 0; j < out; ++j) {
    const Eigen::Index raw = std::clamp<Eigen::Index>(j - delay, 0, n - 1);
    double d2 = 0;
    for (int i = 0; i < 3; ++i) d2 += std::pow(smoothed[i](j) - plan.position[i](raw), 2);
    deviation = std::max(deviation, std::sqrt(d2));
  }
  plan.max_smoothing_deviation_mm = deviation;
  plan.path_speed = average(plan.path_speed);
  plan.position = std::move(smoothed);
  for (std::size_t& sample : plan.move_end_sample) sample += static_cast<std::size_t>(delay);
  plan.duration_s = static_cast<double>(out - 1) * ts;
}

}  // namespace quell::detail
