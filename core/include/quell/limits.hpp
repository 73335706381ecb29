// Kinematic limits |N_r p| <= L_r (command) and |N~_r p| <= L_r (output) at every sample,
// served lazily to the QP (Eq. 8 and the note after it).
#pragma once

#include <memory>
#include <vector>

#include "quell/bspline.hpp"
#include "quell/job.hpp"
#include "quell/plant.hpp"
#include "quell/qp.hpp"

namespace quell {

class KinematicLimitConstraints : public ConstraintOracle {
 public:
  /// `basis` must hold derivatives up to the highest limited order; `first_sample` offsets the
  /// times in messages (windows of a limited look-ahead solve).
  KinematicLimitConstraints(const SampledBasis& basis, const LinearSystem& plant,
                            const Limits& limits, double sample_time_s, long first_sample = 0);
  ~KinematicLimitConstraints() override;

  long most_violated(const Eigen::VectorXd& p, double tolerance) override;
  LinearConstraint constraint(long id) override;
  std::string describe(long id) const override;

  /// Largest |signal| / L over all limits at p (<= 1 when every limit holds).
  double worst_ratio(const Eigen::VectorXd& p) const;

 private:
  struct Limit {
    bool output;  // on the predicted output instead of the command
    int order;    // r = 1 velocity, 2 acceleration, 3 jerk
    double value;
  };
  Eigen::VectorXd signal(const Limit& limit, const Eigen::VectorXd& p) const;
  long id(std::size_t limit, bool upper, long sample) const;
  struct CommandBands;  // command limits' knot-span groups and their bounded search

  const SampledBasis& basis_;
  const LinearSystem& plant_;
  double ts_;
  long first_sample_;
  std::vector<Limit> limits_;
  std::unique_ptr<CommandBands> bands_;
};

}  // namespace quell
