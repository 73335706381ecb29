// Optimality checks of a QP result shared by the QP and limit tests (issue 3: KKT residuals).
#pragma once

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "quell/least_squares.hpp"
#include "quell/qp.hpp"

namespace quell::testing {

/// KKT: H p - b = Q^T lambda + sum u_i a_i with u_i >= 0, every active row tight to 1e-9.
inline void expect_kkt(const NormalEquations& ne, const EqualityConstraints& eq, const QpResult& qp,
                       ConstraintOracle& oracle, const std::string& context = "") {
  Eigen::VectorXd residual = ne.H * qp.p - ne.b - eq.Q.transpose() * qp.equality_multipliers;
  for (std::size_t i = 0; i < qp.active_ids.size(); ++i) {
    const LinearConstraint c = oracle.constraint(qp.active_ids[i]);
    EXPECT_GE(qp.active_multipliers[i], 0.0) << context;
    EXPECT_NEAR(c.a.dot(qp.p), c.c, 1e-9 * std::abs(c.c)) << context;
    residual -= qp.active_multipliers[i] * c.a;
  }
  EXPECT_LE(residual.cwiseAbs().maxCoeff(), 1e-8 * ne.b.cwiseAbs().maxCoeff()) << context;
}

}  // namespace quell::testing
