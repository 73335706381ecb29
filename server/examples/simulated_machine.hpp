// quell-controller --simulate-plant: a "true" plant per axis that executes the commands the
// service returns, with measurement noise and delay, so that a stream can learn from it.
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <random>
#include <vector>

#include "quell/plant.hpp"

namespace quell::examples {

struct SimulationOptions {
  double noise_std = 0;    ///< Gaussian measurement noise, position units
  long delay_samples = 0;  ///< the value reported for command sample k is y_true(k - D)
  std::uint64_t seed = 1;  ///< noise seed
};

/// One true plant per axis, from rest in equilibrium with its first command sample
/// (deviation form: y = u0 + G (u - u0)), simulated sample by sample.
class SimulatedMachine {
 public:
  /// `plants_file`: a C1 plant, or {"plants": [...]} matched to the axes in order. Throws
  /// std::runtime_error naming the problem (too few plants, invalid model).
  SimulatedMachine(const std::filesystem::path& plants_file, std::size_t axes, double sample_time_s,
                   const SimulationOptions& options);

  /// Executes the next command samples of axis `a`; appends to truth() and measured().
  void execute(std::size_t a, const std::vector<double>& command);

  /// Noise-free output / reported measurement per axis, indexed by command sample.
  const std::vector<double>& truth(std::size_t a) const { return axes_[a].truth; }
  const std::vector<double>& measured(std::size_t a) const { return axes_[a].measured; }

 private:
  struct Axis {
    LinearSystem plant;
    Eigen::VectorXd state;
    double u0 = 0;
    std::vector<double> truth, measured;
  };
  std::vector<Axis> axes_;
  SimulationOptions options_;
  std::mt19937_64 random_;
  std::normal_distribution<double> noise_;
};

}  // namespace quell::examples
