#pragma once
// Landmark extraction as a fixed sparse linear map of the mesh: row k of the kNumCarKeypoints × n matrix L
// holds keypoint k's weights on the vertices, so the 66 landmarks of a mesh V (n×3) are L·V — e_v for a
// landmark vertex v, the barycentric weights on the face's corners for a surface point (surface_points.h),
// an empty row where a keypoint has no landmark. Because L is fixed, every Jacobian through it is L itself.
#include <vector>

#include <Eigen/SparseCore>

#include "libshape/landmarks/surface_points.h"

namespace shape {

using LandmarkMap = Eigen::SparseMatrix<double, Eigen::RowMajor>;

// From vertex ids (kNumCarKeypoints of them, −1: none) on n-vertex meshes. Throws shape::Error when the
// count is wrong or an id is below −1 or ≥ n.
LandmarkMap vertex_landmark_map(const std::vector<int>& landmarks, int n);

// From surface points (kNumCarKeypoints, face −1: none) on n-vertex meshes. Throws shape::Error when the
// count is wrong, a corner is out of range, or the weights are negative, not finite or do not sum to 1
// (within 1e-9).
LandmarkMap surface_landmark_map(const std::vector<SurfacePoint>& points, int n);

}  // namespace shape
