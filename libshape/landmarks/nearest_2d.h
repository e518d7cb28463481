#pragma once
// Exact nearest neighbours in the image plane with FLANN's single kd-tree (exact search, so the result is
// deterministic and independent of thread count).
#include <vector>

#include <Eigen/Core>

namespace shape {

// For each row of `queries` (m×2), the row index into `points` (n×2) of its nearest point and the Euclidean
// distance to it. Ties go to whichever point FLANN's tree visits first (fixed for fixed input).
// Throws shape::Error when n = 0, either matrix is not 2 columns wide, or a coordinate is not finite.
void nearest_2d(const Eigen::MatrixXd& points, const Eigen::MatrixXd& queries, std::vector<int>& index,
                std::vector<double>& distance);

}  // namespace shape
