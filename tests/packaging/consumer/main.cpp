// Uses the installed quell::core: a two-mode plant of Eq. 1 whose DC gain is known in closed
// form (G(0) = sum alpha_i / w_i^2 = 0.5 + 0.25), and a mode with negative damping that
// validate() must refuse naming the field. Exit 0 only if both hold.
#include <cmath>
#include <iostream>
#include <numbers>

#include "quell/error.hpp"
#include "quell/plant.hpp"

int main() {
  const auto mode = [](double hz, double zeta, double share) {
    const double w = 2 * std::numbers::pi * hz;
    return quell::Mode{.frequency_hz = hz, .damping_ratio = zeta, .alpha = share * w * w};
  };
  const quell::ModalModel plant{{mode(20.5, 0.09, 0.5), mode(57.0, 0.03, 0.25)}};
  quell::validate(plant);
  const double gain = quell::dc_gain(quell::to_state_space(plant));
  if (std::abs(gain - 0.75) > 1e-9) {
    std::cerr << "dc_gain " << gain << ", expected 0.75\n";
    return 1;
  }
  try {
    quell::validate(quell::ModalModel{{mode(20.5, -0.1, 1.0)}});
    std::cerr << "a mode with negative damping was accepted\n";
    return 1;
  } catch (const quell::InvalidInput& error) {
    std::cout << "refused: " << error.what() << '\n';
  }
  std::cout << "dc_gain " << gain << " (expected 0.75)\n";
  return 0;
}
