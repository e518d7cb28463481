#pragma once
// A barrier that keeps every face of a deforming template oriented as it is on the template: the
// penalty
//   Σ_f max(0, m − c_f)²,   c_f = n_f · t̂_f / (|n_f| + ε),
// with n_f the face's (unnormalized) normal in the deformed mesh, t̂_f its unit normal on the template and
// m the margin. c_f is the cosine between the two normals, damped for faces shrinking to a point (ε, in
// the units of |n_f|, twice an area), so it is smooth everywhere. A face counts as flipped in
// eval/mesh_quality.h when c_f < 0; the margin m > 0 starts the penalty a little before that, so that
// faces which the silhouettes push edge-on do not tip over.
//
// Why not only self-intersections: a closed embedded mesh has no self-intersection, yet its faces can
// still point against the template's (the side of a wheel facing the car's centre plane, covered by
// vertices from the template's side instead of its bottom). Such a mesh is embedded, but its
// correspondence to the template folds, and PCA of folded meshes blends into folded shapes.
#include <Eigen/Core>

namespace shape {

class OrientationBarrier {
 public:
  // templV (n×3), F (m×3, indices in [0, n)): the template, whose face normals are the reference.
  // margin in [0, 1), epsilon > 0 (twice an area, the deformed mesh's units).
  // Throws shape::Error when templV is not n×3, an index of F is out of range, margin or epsilon is out of
  // range, or a template face is degenerate (zero normal: no reference orientation).
  OrientationBarrier(const Eigen::MatrixXd& templV, const Eigen::MatrixXi& F, double margin, double epsilon);

  // Returns the penalty and ADDS weight · d(penalty)/dV to grad (n×3) when grad is not null. V: n×3.
  double accumulate(const Eigen::MatrixXd& V, double weight = 1.0, Eigen::MatrixXd* grad = nullptr) const;

 private:
  Eigen::MatrixXi F_;
  Eigen::MatrixX3d reference_;  // unit template normal per face
  double margin_, epsilon_;
};

}  // namespace shape
