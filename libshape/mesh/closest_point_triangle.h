#pragma once
// The point of a triangle nearest to a query point, as barycentric coordinates (Ericson, Real-Time
// Collision Detection, 5.1.5: the Voronoi regions of the vertices, then of the edges, then the interior),
// for terms that keep a correspondence on a deforming mesh as fixed barycentric weights
// (deform/surface_completeness.h).
#include <Eigen/Core>

namespace shape {

// Barycentric coordinates (u, v, w), u + v + w = 1, all ≥ 0, of the point u·a + v·b + w·c of triangle
// (a, b, c) nearest to p. A degenerate triangle (collinear or coincident corners) gets the nearest point of
// its edges or corners, found by the same region tests. Never throws; a non-finite input gives
// non-finite coordinates.
Eigen::Vector3d closest_point_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

}  // namespace shape
