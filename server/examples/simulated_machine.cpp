#include "simulated_machine.hpp"

#include <fstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "quell/codec/json_codec.hpp"
#include "quell/error.hpp"

namespace quell::examples {

SimulatedMachine::SimulatedMachine(const std::filesystem::path& plants_file, std::size_t axes,
                                   double sample_time_s, const SimulationOptions& options)
    : options_(options), random_(options.seed), noise_(0.0, 1.0) {
  std::ifstream file(plants_file);
  if (!file) throw std::runtime_error("cannot read " + plants_file.string());
  const nlohmann::json document = nlohmann::json::parse(file);
  std::vector<nlohmann::json> plants;
  if (document.is_object() && document.contains("plants"))
    plants = document.at("plants").get<std::vector<nlohmann::json>>();
  else
    plants.assign(axes, document);  // one plant for every axis
  if (plants.size() < axes)
    throw std::runtime_error(plants_file.string() + " has " + std::to_string(plants.size()) +
                             " plants for " + std::to_string(axes) + " axes");
  for (std::size_t a = 0; a < axes; ++a) {
    try {
      const PlantModel model = codec::plant_from_json(plants[a]).model;
      Axis axis;
      axis.plant = discretize_zoh(to_state_space(model), sample_time_s);
      axis.state = Eigen::VectorXd::Zero(axis.plant.order());
      axes_.push_back(std::move(axis));
    } catch (const InvalidInput& error) {
      throw std::runtime_error(plants_file.string() + ": plants[" + std::to_string(a) + "]." +
                               error.field() + ": " + error.problem());
    }
  }
}

void SimulatedMachine::execute(std::size_t a, const std::vector<double>& command) {
  Axis& axis = axes_[a];
  for (const double u : command) {
    if (axis.truth.empty()) axis.u0 = u;
    const double deviation = u - axis.u0;
    axis.truth.push_back(axis.u0 + axis.plant.C.dot(axis.state) + axis.plant.D * deviation);
    axis.state = axis.plant.A * axis.state + axis.plant.B * deviation;
    const long k = static_cast<long>(axis.truth.size()) - 1;
    const double seen = k >= options_.delay_samples
                            ? axis.truth[static_cast<std::size_t>(k - options_.delay_samples)]
                            : axis.u0;
    axis.measured.push_back(seen + options_.noise_std * noise_(random_));
  }
}

}  // namespace quell::examples
