// Strictly convex QP with few equalities and many lazily generated inequalities (Eq. 8 with
// limits), solved by the dual active-set method of Goldfarb and Idnani (1983).
#pragma once

#include <functional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "quell/least_squares.hpp"

namespace quell {

/// One inequality a^T p >= c.
struct LinearConstraint {
  Eigen::VectorXd a;
  double c = 0;
};

/// Supplies inequality constraints on demand: a limit applies at every sample, so there may be
/// 10^5 rows of which a handful are active; the solver asks only for violated ones.
class ConstraintOracle {
 public:
  virtual ~ConstraintOracle() = default;
  /// The constraint with the largest violation at p relative to its limit, if that relative
  /// violation exceeds `tolerance`; -1 when p satisfies every constraint.
  virtual long most_violated(const Eigen::VectorXd& p, double tolerance) = 0;
  virtual LinearConstraint constraint(long id) = 0;
  /// The same row written into `a` (already sized to the unknowns) and its bound into `c`;
  /// oracles used in a loop override it to avoid allocating.
  virtual void constraint_into(long id, Eigen::VectorXd& a, double& c) {
    LinearConstraint row = constraint(id);
    a = row.a;
    c = row.c;
  }
  /// "limits.command.velocity at t = 0.0123 s (sample 123)".
  virtual std::string describe(long id) const = 0;
};

enum class QpStatus { kOptimal, kInfeasible, kMaxIterations, kIllConditioned, kCancelled };

struct QpSettings {
  int max_iterations = 5000;            ///< constraint additions and drops together
  double feasibility_tolerance = 1e-9;  ///< allowed violation relative to each limit
  /// Asked before every iteration (one costs O(n q) at n unknowns and q active rows: long jobs
  /// spend seconds here); false stops the solve with kCancelled.
  std::function<bool()> keep_going;
};

struct QpResult {
  QpStatus status = QpStatus::kIllConditioned;
  Eigen::VectorXd p;  ///< optimal point; empty unless status is kOptimal
  int iterations = 0;
  int active_constraints = 0;  ///< inequalities active at the solution
  /// KKT certificate: H p - b = Q^T lambda + sum_i u_i a_i with u_i >= 0 for the oracle's
  /// active inequality ids (the objective is 1/2 p^T H p - b^T p up to the factor 2).
  Eigen::VectorXd equality_multipliers;  ///< lambda
  std::vector<long> active_ids;
  std::vector<double> active_multipliers;  ///< u_i
  std::string message;                     ///< for non-optimal results: which constraint and why
};

/// minimize p^T H p - 2 b^T p subject to Q p = z and the oracle's inequalities.
QpResult solve_qp(const NormalEquations& ne, const EqualityConstraints& eq,
                  ConstraintOracle& oracle, const QpSettings& settings = {});

/// The same with H given by its factor (dense or structured; `factor` must be ok).
QpResult solve_qp(const NormalSolver& factor, const Eigen::VectorXd& b,
                  const EqualityConstraints& eq, ConstraintOracle& oracle,
                  const QpSettings& settings = {});

/// The same solver with reusable storage, for many QPs of one size (the windows of a limited
/// look-ahead solve): once sized it does not allocate, H comes as its (cacheable) factor, and
/// `warm_start` may guess the active set (e.g. the previous window's, in this window's ids).
/// A guess only changes the starting point: guessed rows that are dependent are skipped, rows
/// with negative multipliers are dropped, and the dual active-set method then runs to the
/// same unique optimum as a cold start.
class QpWorkspace {
 public:
  /// `factor` must be a factor of H (ScaledCholesky or structured) that is ok.
  QpStatus solve(const NormalSolver& factor, const Eigen::VectorXd& b,
                 const EqualityConstraints& eq, ConstraintOracle& oracle,
                 const QpSettings& settings = {}, std::span<const long> warm_start = {});

  const Eigen::VectorXd& p() const { return p_; }  ///< optimum (after kOptimal)
  int iterations() const { return iterations_; }
  /// Guessed rows that entered the starting active set and stayed (warm start only).
  int warm_kept() const { return warm_kept_; }
  std::span<const long> active_ids() const { return active_ids_; }
  std::span<const double> active_multipliers() const { return active_multipliers_; }
  const Eigen::VectorXd& equality_multipliers() const { return lambda_; }
  const std::string& message() const { return message_; }  ///< for non-optimal results

 private:
  void reserve(Eigen::Index n);
  void reserve_rows(Eigen::Index q);
  void prepare(const NormalSolver& factor, const Eigen::VectorXd& a);
  bool directions();
  void add_row(const Eigen::VectorXd& a, double zn, double c, double u, bool equality, long id);
  void drop_row(Eigen::Index j);
  bool recompute_multipliers();
  void solve_schur_in_place(Eigen::Ref<Eigen::VectorXd> v) const;
  Eigen::Index most_negative_multiplier() const;
  bool polish();

  Eigen::Index q_ = 0;  // active rows (equalities first)
  // Scaled rows a_i, H^-1 a_i, and the Cholesky factor L of S = N^T H^-1 N, kept up to date as
  // rows come and go. Columns for the active rows grow on demand (n x n would be 20 GB at
  // n = 50,000 unknowns), and are kept for the next solve.
  Eigen::MatrixXd N_, V_, L_;
  Eigen::VectorXd c_, u_, x_, x0_, z_, z0_, r_, w_, l_, a_, rhs_, p_, lambda_;
  std::vector<char> equality_;
  std::vector<long> id_;
  std::vector<long> active_ids_;
  std::vector<double> active_multipliers_;
  int iterations_ = 0, warm_kept_ = 0;
  std::string message_;
};

}  // namespace quell
