#pragma once
// Nearest points on a fixed triangle mesh or soup, for the evaluation's surface distances
// (eval/point_mesh_distance.h), the conversion's 3D surface term (deform/surface_attraction.h) and the
// sagittal plane's mirror distances (mesh/sagittal_plane.h). A bounding-volume hierarchy (median splits,
// four triangles a leaf) searched nearer child first, with exact point-to-triangle nearest points in double
// (mesh/closest_point_triangle.h); tests/test_eval.cpp checks it against a search over every triangle with
// a plane-projection reference. It replaced CGAL's AABB tree, which visits children in a fixed order
// (docs/conversion.md, bench_mesh, has the speed-up). Built once; queries are read-only and may run
// concurrently.
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace shape {

class ClosestPointTree {
 public:
  // Indexes the triangles of (V, F), only those with use_face[f] true when use_face is non-empty. Zero-area
  // faces are skipped: they add no surface, and the point-to-triangle formula divides by the area.
  // `what` names the caller in error messages.
  // Throws shape::Error when V or F does not have 3 columns, an index is out of range, use_face is neither
  // empty nor of size F.rows(), or no face of positive area remains.
  ClosestPointTree(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::vector<bool>& use_face = {},
                   const char* what = "closest point tree");
  ~ClosestPointTree();
  ClosestPointTree(ClosestPointTree&&) noexcept;
  ClosestPointTree& operator=(ClosestPointTree&&) noexcept;

  // The point of the indexed surface nearest to q; of several at the same distance, the one found first.
  // NaN (all three coordinates) for a non-finite q, or one whose squared distance overflows.
  Eigen::Vector3d closest_point(const Eigen::Vector3d& q) const;
  // The same, starting the search from `hint` (any point; the previous answer for a slowly moving query
  // bounds the search and makes it cheaper). The answer does not depend on the hint but for ties.
  Eigen::Vector3d closest_point(const Eigen::Vector3d& q, const Eigen::Vector3d& hint) const;
  double distance(const Eigen::Vector3d& q) const;
  int triangles() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace shape
