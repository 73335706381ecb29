// Travel limit rows for the QP. Ids encode (command/output, upper/lower, sample).
#include "travel_limits.hpp"

#include <cstdio>
#include <limits>

#include "quell/filter.hpp"

namespace quell::detail {

TravelLimitConstraints::TravelLimitConstraints(const BandedMatrix& N, const LinearSystem& plant,
                                               std::optional<TravelRange> command,
                                               std::optional<TravelRange> output, double u0,
                                               double sample_time_s, double scale)
    : N_(N),
      plant_(plant),
      command_(command),
      output_(output),
      u0_(u0),
      ts_(sample_time_s),
      scale_(scale) {}

Eigen::VectorXd TravelLimitConstraints::position(bool output, const Eigen::VectorXd& p) const {
  Eigen::VectorXd x = N_ * p;
  if (output) x = simulate(plant_, x);  // N~ p' = G N p'
  x.array() += u0_;
  return x;
}

long TravelLimitConstraints::most_violated(const Eigen::VectorXd& p, double tolerance) {
  long worst_id = -1;
  double worst = tolerance * scale_;
  const long rows = N_.rows();
  for (int f = 0; f < 2; ++f) {
    const std::optional<TravelRange>& range = f == 0 ? command_ : output_;
    if (!range) continue;
    const Eigen::VectorXd x = position(f == 1, p);
    for (long k = 0; k < rows; ++k) {
      if (range->max && x(k) - *range->max > worst)
        worst = x(k) - *range->max, worst_id = (f * 2) * rows + k;
      if (range->min && *range->min - x(k) > worst)
        worst = *range->min - x(k), worst_id = (f * 2 + 1) * rows + k;
    }
  }
  return worst_id;
}

LinearConstraint TravelLimitConstraints::constraint(long id) {
  const long rows = N_.rows();
  const long k = id % rows;
  const bool upper = (id / rows) % 2 == 0;
  const bool output = id / rows / 2 == 1;
  const TravelRange& range = output ? *output_ : *command_;
  Eigen::VectorXd row = Eigen::VectorXd::Zero(N_.cols);
  if (output) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(rows);  // row k of G N: N^T G^T e_k
    e(k) = 1.0;
    row = N_.transpose_times(simulate_adjoint(plant_, e));
  } else {
    row.segment(N_.first_col[k], N_.width) = N_.values.row(k).transpose();
  }
  // upper: -row p' >= -(max - u0); lower: row p' >= min - u0.
  if (upper) return {-row, -(*range.max - u0_)};
  return {row, *range.min - u0_};
}

std::string TravelLimitConstraints::describe(long id) const {
  const long rows = N_.rows();
  const long k = id % rows;
  const bool upper = (id / rows) % 2 == 0;
  const bool output = id / rows / 2 == 1;
  const TravelRange& range = output ? *output_ : *command_;
  char buf[200];
  std::snprintf(buf, sizeof buf, "limits.%s.position.%s (%g) at t = %.6g s (sample %ld)",
                output ? "output" : "command", upper ? "max" : "min",
                upper ? *range.max : *range.min, k * ts_, k);
  return buf;
}

double TravelLimitConstraints::worst_excess(const Eigen::VectorXd& p) const {
  double worst = -std::numeric_limits<double>::infinity();
  for (int f = 0; f < 2; ++f) {
    const std::optional<TravelRange>& range = f == 0 ? command_ : output_;
    if (!range) continue;
    const Eigen::VectorXd x = position(f == 1, p);
    if (range->max) worst = std::max(worst, x.maxCoeff() - *range->max);
    if (range->min) worst = std::max(worst, *range->min - x.minCoeff());
  }
  return worst;
}

long OracleUnion::most_violated(const Eigen::VectorXd& p, double tolerance) {
  for (std::size_t i = 0; i < oracles_.size(); ++i) {
    const long id = oracles_[i]->most_violated(p, tolerance);
    if (id >= 0) return static_cast<long>(i) * kStride + id;
  }
  return -1;
}

LinearConstraint OracleUnion::constraint(long id) {
  return oracles_[id / kStride]->constraint(id % kStride);
}

void OracleUnion::constraint_into(long id, Eigen::VectorXd& a, double& c) {
  oracles_[id / kStride]->constraint_into(id % kStride, a, c);
}

std::string OracleUnion::describe(long id) const {
  return oracles_[id / kStride]->describe(id % kStride);
}

}  // namespace quell::detail
