// Travel limits min <= x <= max at every sample on the command (N p) and on the predicted
// output (N~ p), in absolute position: the solver's unknowns are deviations p' = p - u0 from
// the equilibrium start u0 = x_d(0), so the bounds on N p' are min - u0 and max - u0 (claim 4).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "quell/bspline.hpp"
#include "quell/job.hpp"
#include "quell/plant.hpp"
#include "quell/qp.hpp"

namespace quell::detail {

class TravelLimitConstraints : public ConstraintOracle {
 public:
  /// `scale` sets what a relative violation is relative to (position units, > 0).
  TravelLimitConstraints(const BandedMatrix& N, const LinearSystem& plant,
                         std::optional<TravelRange> command, std::optional<TravelRange> output,
                         double u0, double sample_time_s, double scale);

  long most_violated(const Eigen::VectorXd& p, double tolerance) override;
  LinearConstraint constraint(long id) override;
  std::string describe(long id) const override;

  /// Largest violation at p (position units, <= 0 when every travel limit holds).
  double worst_excess(const Eigen::VectorXd& p) const;
  bool any() const { return command_ || output_; }
  const std::optional<TravelRange>& command() const { return command_; }
  const std::optional<TravelRange>& output() const { return output_; }

 private:
  /// Absolute position of the command (output = false) or the predicted output at p'.
  Eigen::VectorXd position(bool output, const Eigen::VectorXd& p) const;

  const BandedMatrix& N_;
  const LinearSystem& plant_;
  std::optional<TravelRange> command_, output_;
  double u0_, ts_, scale_;
};

/// Several oracles as one: ids of oracle i are offset by i * kStride. The first oracle with a
/// violated row answers (the dual active-set method needs a violated row, not the worst).
class OracleUnion : public ConstraintOracle {
 public:
  static constexpr long kStride = 1L << 40;
  explicit OracleUnion(std::vector<ConstraintOracle*> oracles) : oracles_(std::move(oracles)) {}
  long most_violated(const Eigen::VectorXd& p, double tolerance) override;
  LinearConstraint constraint(long id) override;
  void constraint_into(long id, Eigen::VectorXd& a, double& c) override;
  std::string describe(long id) const override;

 private:
  std::vector<ConstraintOracle*> oracles_;
};

}  // namespace quell::detail
