// The full look-ahead normal matrix H = sum_t w_t^2 (G N_t)^T (G N_t) (Eq. 9, 13) in stage
// form, factored in O(n) time and memory instead of O(n^3) and O(n^2).
//
// Stage g holds the samples whose basis row starts at column g (one knot span): they depend on
// the control points p_g..p_g+m and on each term's plant state s_g at the span's first sample,
// and leave the state s_g+1 = A^h s_g + X p_g..g+m. So p^T H p = sum_g x_g^T W_g x_g with
// x_g = [s_g; p_g..p_g+m], and eliminating p_n-1, p_n-2, ... in turn is a backward Riccati
// recursion on z_g = [s_g; p_g..p_g+m-1] (a reverse block LDL^T of H that carries the
// off-band coupling, rank <= nx per term, in the states). Solves are one backward and one
// forward sweep, O(n (nx + m)^2). Spans with the same sample count and basis values share
// W_g and the transition (uniform knots: a handful of shapes for the whole trajectory).
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "quell/least_squares.hpp"
#include "quell/plant.hpp"

namespace quell::detail {

/// Control points from which compensate() takes the stage form (a test may lower it to run
/// both paths on one job).
int& structured_min_control_points();

/// Whether the stage form applies: every weighted term's basis has the same row layout.
bool structured_form_applies(const std::vector<TrackingTerm>& terms);

class StructuredNormal final : public NormalSolver {
 public:
  /// Builds and factors H for the weighted terms (their targets are not read). `progress(f)`,
  /// f in [0, 1], is asked every few hundred spans; false stops the work (cancelled()).
  StructuredNormal(const LinearSystem& plant, const std::vector<TrackingTerm>& terms,
                   const std::function<bool(double)>& progress = {});

  /// Positive definite with rcond() >= kMinReciprocalCondition (as ScaledCholesky::ok).
  bool ok() const { return ok_; }
  bool cancelled() const { return cancelled_; }
  /// Reciprocal 1-norm condition estimate of D H D (Hager-Higham, both norms estimated).
  double rcond() const { return rcond_; }
  Eigen::Index size() const { return n_; }
  const Eigen::VectorXd& diagonal() const { return diag_; }  ///< diag H

  const Eigen::VectorXd& scaling() const override { return d_; }
  void solve_scaled_in_place(Eigen::Ref<Eigen::VectorXd> x) const override;

  /// Factors H + T instead, T block diagonal with stage g's (m + 1) x (m + 1) block on
  /// p_g..p_g+m, stored column-major in column g of `stage_terms` (a barrier Hessian A^T D A
  /// for limit rows that touch one stage each, or a regularization). Empty: H itself. With
  /// `estimate_condition`, rcond() and ok() are those of H + T; otherwise ok() only says
  /// that the factorization went through (the interior-point steps need no estimate).
  bool refactor(const Eigen::MatrixXd& stage_terms, bool estimate_condition = false);

  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;  ///< (H + T)^-1 b (after ok())
  /// H p, without the stage terms of refactor().
  Eigen::VectorXd multiply(const Eigen::VectorXd& p) const;
  int degree() const { return m_; }
  std::size_t bytes() const;  ///< storage held, for reports

 private:
  struct Shape {
    Eigen::MatrixXd W;  // dx x dx stage cost, x = [s (S); p_g..p_g+m (m + 1)]
    Eigen::MatrixXd M;  // nz x dx: z_g+1 = M x_g, z = [s; p_g+1..p_g+m]
  };
  bool build_stages(const LinearSystem& plant, const std::vector<TrackingTerm>& terms,
                    const std::function<bool(double)>& progress);
  void compute_diagonal();
  void scale_from_diagonal();
  bool factor(const std::function<bool(double)>& progress);
  double estimate_rcond() const;
  Eigen::VectorXd multiply_with_terms(const Eigen::VectorXd& p) const;  // (H + T) p

  Eigen::Index n_ = 0;  // control points
  int m_ = 0;           // degree: a stage touches m + 1 control points
  int S_ = 0;           // plant states of all terms
  int nz_ = 0, dx_ = 0;
  int G_ = 0;  // stages, n - m
  std::vector<Shape> shapes_;
  std::vector<int> shape_of_;          // per stage
  Eigen::MatrixXd terms_;              // stage terms of refactor(), (m + 1)^2 x G, or empty
  Eigen::MatrixXd K_;                  // nz x G: v_g = lv_g / Qvv_g - K_g^T z_g
  Eigen::VectorXd Qvv_;                // G pivots
  Eigen::LLT<Eigen::MatrixXd> first_;  // of the scaled Hessian in p_0..p_m-1 after elimination
  Eigen::VectorXd diag_, d_;
  double rcond_ = 0;
  bool ok_ = false, cancelled_ = false;
};

}  // namespace quell::detail
