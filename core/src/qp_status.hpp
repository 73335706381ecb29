// The job's solver status of a QP outcome (the two enums name the same cases).
#pragma once

#include "quell/job.hpp"
#include "quell/qp.hpp"

namespace quell::detail {

inline SolverStatus to_solver_status(QpStatus s) {
  switch (s) {
    case QpStatus::kOptimal:
      return SolverStatus::kOptimal;
    case QpStatus::kInfeasible:
      return SolverStatus::kInfeasible;
    case QpStatus::kMaxIterations:
      return SolverStatus::kMaxIterations;
    case QpStatus::kIllConditioned:
      return SolverStatus::kIllConditioned;
    case QpStatus::kCancelled:
      return SolverStatus::kCancelled;
  }
  return SolverStatus::kIllConditioned;
}

}  // namespace quell::detail
