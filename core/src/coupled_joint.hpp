// Pieces of the joint solve of a coupled group (internal) shared by the full look-ahead solve
// (coupled_solve.cpp) and the windowed one (coupled_windowed.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Dense>

#include "quell/bspline.hpp"
#include "quell/job.hpp"
#include "quell/metrics.hpp"
#include "quell/mimo.hpp"
#include "quell/qp.hpp"
#include "qp_status.hpp"

namespace quell::detail {

inline constexpr int kJointMaxOrder = 3;
inline const char* const kJointOrderNames[] = {"velocity", "acceleration", "jerk"};

/// |R P + offset| <= limit at every sample (row) of every block. A block is dense over the
/// stacked unknowns (an output limit: every input through that output) or banded on one axis'
/// block (a command limit: N_r p_j). Every block has as many rows; row k is sample
/// first_sample + k.
class JointLimits final : public ConstraintOracle {
 public:
  struct Block {
    Eigen::MatrixXd R;                     ///< dense rows, or empty
    const BandedMatrix* banded = nullptr;  ///< N_r of one axis, at column offset
    Eigen::Index offset = 0;
    double limit = 0;
    std::string label;     ///< "limits.command.velocity on axis 'x'"
    Eigen::VectorXd bias;  ///< the part the unknowns do not move (a window's past); empty: 0
    Eigen::Index rows() const { return banded ? banded->rows() : R.rows(); }
    Eigen::VectorXd times(const Eigen::VectorXd& p) const {
      Eigen::VectorXd v =
          banded ? Eigen::VectorXd(*banded * Eigen::VectorXd(p.segment(offset, banded->cols)))
                 : Eigen::VectorXd(R * p);
      if (bias.size() > 0) v += bias;
      return v;
    }
  };
  JointLimits(std::vector<Block> blocks, Eigen::Index unknowns, double ts, long first_sample = 0)
      : blocks_(std::move(blocks)), unknowns_(unknowns), ts_(ts), first_sample_(first_sample) {}

  long most_violated(const Eigen::VectorXd& p, double tolerance) override {
    long best = -1;
    double worst = tolerance;
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      const Eigen::VectorXd v = blocks_[b].times(p);
      for (Eigen::Index k = 0; k < v.size(); ++k) {
        const double ratio = std::abs(v(k)) / blocks_[b].limit - 1.0;
        if (ratio > worst) {
          worst = ratio;
          best = (static_cast<long>(b) * v.size() + k) * 2 + (v(k) < 0 ? 1 : 0);
        }
      }
    }
    return best;
  }
  LinearConstraint constraint(long id) override {
    const auto [b, k, below] = decode(id);
    const Block& block = blocks_[b];
    const double bias = block.bias.size() > 0 ? block.bias(k) : 0.0;
    // a p + bias <= L as -a p >= bias - L; a p + bias >= -L as a p >= -L - bias.
    LinearConstraint row{Eigen::VectorXd::Zero(unknowns_),
                         below ? -block.limit - bias : bias - block.limit};
    if (block.banded) {
      row.a.segment(block.offset + block.banded->first_col[k], block.banded->width) =
          block.banded->values.row(k).transpose();
    } else {
      row.a = block.R.row(k).transpose();
    }
    if (!below) row.a = -row.a;
    return row;
  }
  std::string describe(long id) const override {
    const auto [b, k, below] = decode(id);
    const long sample = first_sample_ + static_cast<long>(k);
    char buf[96];
    std::snprintf(buf, sizeof buf, " at t = %.6g s (sample %ld)", sample * ts_, sample);
    return blocks_[b].label + buf;
  }
  double worst_ratio(const Eigen::VectorXd& p) const {
    double worst = 0;
    for (const Block& b : blocks_) worst = std::max(worst, max_abs(b.times(p)) / b.limit);
    return worst;
  }
  bool empty() const { return blocks_.empty(); }

 private:
  std::tuple<std::size_t, Eigen::Index, bool> decode(long id) const {
    const Eigen::Index rows = blocks_.front().rows();
    const long sample = id / 2;
    return {static_cast<std::size_t>(sample / rows), sample % rows, (id % 2) == 1};
  }
  std::vector<Block> blocks_;
  Eigen::Index unknowns_;
  double ts_;
  long first_sample_;
};

struct JointSolution {
  SolverStatus status = SolverStatus::kIllConditioned;
  std::string message;
  Eigen::VectorXd P;  ///< stacked p'_j
  double rcond = 0;
  int iterations = 0;
  long windows = 0;  ///< limited look-ahead: windows solved
};

/// Takes a limit QP's outcome into `out` (P on success); a breach the QP should have
/// prevented is reported, never passed on.
inline void take_qp_result(const QpResult& qp, const JointLimits& limits, JointSolution& out) {
  out.iterations += qp.iterations;
  out.status = detail::to_solver_status(qp.status);
  if (qp.status != QpStatus::kOptimal) {
    out.message = qp.message;
    return;
  }
  if (limits.worst_ratio(qp.p) > 1 + 1e-6) {
    out.status = SolverStatus::kInfeasible;
    out.message = "internal check failed: a limit is exceeded after the joint limit solve";
    return;
  }
  out.P = qp.p;
}

/// Limited look-ahead joint solve (lookahead.mode limited): the windows of the SISO path
/// (window_plan.hpp), each a joint least squares / QP over every axis' free control points
/// with the carried MIMO state's free response through every output. Arguments as
/// solve_joint's (coupled_solve.cpp); `eq` holds the whole problem's initial conditions.
JointSolution solve_joint_windowed(const CompensationJob& job, const MimoSystem& plant,
                                   bool diagonal_only, const std::vector<std::string>& names,
                                   const Spline& spline, const SampledBasis& basis,
                                   const std::vector<Eigen::VectorXd>& targets0,
                                   const std::vector<std::vector<Eigen::VectorXd>>& derivatives,
                                   const EqualityConstraints& eq,
                                   const std::function<bool(double)>& progress);

/// Peak bytes of one window of solve_joint_windowed for `m` axes and `samples` samples.
double windowed_joint_memory_bytes(const CompensationJob& job, double m, double samples,
                                   double control_points);

}  // namespace quell::detail
