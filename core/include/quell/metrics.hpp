// Tracking, contour and kinematic metrics (C3 "metrics", "contour").
#pragma once

#include <vector>

#include <Eigen/Dense>

#include "quell/job.hpp"

namespace quell {

double rms(const Eigen::VectorXd& e);
double max_abs(const Eigen::VectorXd& e);

/// Peak |v|, |a|, |j| of a sampled signal by central finite differences.
DerivativePeaks finite_difference_peaks(const Eigen::VectorXd& x, double sample_time_s);

/// Distance from each row of `points` (samples x axes) to the polyline through the rows of
/// `path`. Exact (minimum over all segments), pruned by a tree of segment bounding boxes.
Eigen::VectorXd contour_errors(const Eigen::MatrixXd& path, const Eigen::MatrixXd& points);

/// The same for several point sets against one path (one search tree for all of them).
std::vector<Eigen::VectorXd> contour_errors_batch(
    const Eigen::MatrixXd& path, const std::vector<const Eigen::MatrixXd*>& point_sets);

/// First derivative by numpy.gradient's rule (central inside, second-order one-sided edges).
Eigen::VectorXd gradient(const Eigen::VectorXd& x, double sample_time_s);

}  // namespace quell
