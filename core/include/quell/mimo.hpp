// Multi-input multi-output plants of a coupled axis group (claim 11; C1 "mimo_state_space" and
// "mimo_modal") and their conversion to one discrete state space.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Dense>

#include "quell/plant.hpp"

namespace quell {

/// x' = a x + b u, y = c x + d u (continuous), or s(k+1) = a s(k) + b u(k), y(k) = c s(k) +
/// d u(k) when `sample_time_s` is set. Input j and output j belong to the group's axis j.
struct MimoStateSpaceModel {
  Eigen::MatrixXd a;  ///< nx x nx
  Eigen::MatrixXd b;  ///< nx x axes
  Eigen::MatrixXd c;  ///< axes x nx
  Eigen::MatrixXd d;  ///< axes x axes (empty: zero)
  std::optional<double> sample_time_s;
};

/// One shared mode: G_ij(s) += (out_i in_j + out_vel_i in_j s) / (s^2 + 2 zeta w s + w^2),
/// i.e. Eq. 1's alpha_ij = output_shape_i input_shape_j and beta_ij likewise. Realized with the
/// states [q, q'] of the mode: q' = v + iv.u, v' = -w^2 q - 2 zeta w v + in.u, y += out q +
/// out_vel v; with an input_velocity_shape iv the numerator becomes
/// out ((s + 2 zeta w) iv^T + in^T) + out_vel (s in^T - w^2 iv^T), which holds any complex
/// rank-1 residue (a non-proportionally damped mode: an identified coupled plant's racking).
struct MimoMode {
  double frequency_hz = 0;
  double damping_ratio = 0;
  Eigen::VectorXd input_shape;            ///< participation of each input (axes), 1/s^2
  Eigen::VectorXd output_shape;           ///< mode shape at each output (axes)
  Eigen::VectorXd output_velocity_shape;  ///< beta part (axes); empty: zero
  Eigen::VectorXd input_velocity_shape;   ///< input into q itself (axes), 1/s; empty: zero
};

struct MimoModalModel {
  std::vector<MimoMode> modes;
};

using MimoPlantModel = std::variant<MimoStateSpaceModel, MimoModalModel>;

/// Square MIMO state space, continuous or discrete (then `sample_time_s` is set).
struct MimoSystem {
  Eigen::MatrixXd A, B, C, D;
  std::optional<double> sample_time_s;
  int order() const { return static_cast<int>(A.rows()); }
  int inputs() const { return static_cast<int>(B.cols()); }
  int outputs() const { return static_cast<int>(C.rows()); }
};

/// Throws InvalidInput (field relative to the model object, e.g. "modes[1].input_shape") for
/// non-finite numbers, sizes that do not match `axes` inputs and outputs, unstable plants.
void validate(const MimoPlantModel& model, int axes);

MimoSystem to_state_space(const MimoPlantModel& model);

/// Exact ZOH of every input at once (expm of [[A, B], [0, 0]] Ts); a discrete model must have
/// this sample time (InvalidInput "sample_time_s").
MimoSystem discretize_zoh(const MimoSystem& system, double sample_time_s);

/// The SISO channel G_ij: input j to output i.
LinearSystem channel(const MimoSystem& system, int output, int input);

/// Outputs (rows x outputs) from rest driven by inputs U (rows x inputs).
Eigen::MatrixXd simulate(const MimoSystem& system, const Eigen::MatrixXd& U);

}  // namespace quell
