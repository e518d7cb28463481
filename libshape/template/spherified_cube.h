#pragma once
// The default conversion template: a cube whose faces are split into n×n quads (two triangles each) and
// mapped onto the unit sphere. n = 15 gives GSNet's topology size: 6n²+2 = 1352 vertices, 12n² = 2700 faces.
#include <Eigen/Core>

namespace shape {

// How cube points are carried onto the sphere.
enum class CubeToSphere {
  Normalize,   // p / |p| (gnomonic): triangles shrink by ~3× towards the cube's corners
  Spherified,  // Nowell's map x·sqrt(1 − y²/2 − z²/2 + y²z²/3): near-equal areas
  EqualAngle,  // tangent warp tan(π/4·u) before normalizing: equal angular steps along each face axis
};

// Writes the template into V (6n²+2 × 3, on the unit sphere) and F (12n² × 3, outward-oriented, closed,
// manifold, genus 0). Each quad is split along its shorter diagonal (ties: a fixed one), so the result is
// deterministic. Throws shape::Error when n < 1.
void make_spherified_cube(int n, Eigen::MatrixXd& V, Eigen::MatrixXi& F,
                          CubeToSphere map = CubeToSphere::Spherified);

// Triangle quality of a mesh: the ratio of the shortest to the longest edge over the whole mesh, and the
// smallest and largest interior angles in degrees.
struct TriangleQuality {
  double min_over_max_edge = 0;
  double min_angle_deg = 0;
  double max_angle_deg = 0;
};
TriangleQuality triangle_quality(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

}  // namespace shape
