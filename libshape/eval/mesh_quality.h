#pragma once
// Quality checks of a deformed template: faces whose orientation flipped during deformation, and
// self-intersections. Both are reported per car by `shapekit deform` (issue 3) and by the evaluation.
#include <array>
#include <vector>

#include <Eigen/Core>

namespace shape {

// Number of faces of F whose normal in V points against the same face's normal in V_template
// (dot(n_template, n_deformed) < 0, unnormalized normals). A face that is degenerate in either mesh has a
// zero normal and does not count as flipped.
// Precondition-checked: V_template and V are n×3 with the same n, F is m×3 with indices in [0, n).
// Throws shape::Error when the shapes disagree or an index is out of range.
int count_flipped_faces(const Eigen::MatrixXd& V_template, const Eigen::MatrixXd& V,
                        const Eigen::MatrixXi& F);

// The faces count_flipped_faces counts, in increasing order. Throws as count_flipped_faces.
std::vector<int> flipped_faces(const Eigen::MatrixXd& V_template, const Eigen::MatrixXd& V,
                               const Eigen::MatrixXi& F);

// Number of pairs of faces of the triangle mesh (V, F) that intersect, CGAL's definition
// (Polygon_mesh_processing::self_intersections on a Surface_mesh): two faces intersect when their
// triangles do and the intersection is not an edge or vertex shared by both, so adjacent faces count only
// when they overlap beyond what they share. Degenerate faces are not counted (mesh_info reports them).
// Precondition: (V, F) is an oriented manifold triangle mesh (any deformed template is).
// Throws shape::Error when V is not n×3, F not m×3, an index is out of range or repeated within a face, V is
// not finite, or F cannot be built into a manifold surface mesh (non-manifold or inconsistently oriented).
int count_self_intersections(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// The pairs count_self_intersections counts, each (a, b) with a < b, sorted. Throws as
// count_self_intersections.
std::vector<std::array<int, 2>> self_intersecting_pairs(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

}  // namespace shape
