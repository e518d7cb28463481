#pragma once
// SoftRas's geometry regularizers of a deforming template, with their gradients.
//
// Laplacian: Σ_v |v − mean of v's neighbours|² (uniform weights, neighbours along the template's edges).
// Flatten:   Σ over interior edges (cos θ_e + 1)², θ_e the angle between the two faces' directions away
//            from the shared edge (flat: θ = π, loss 0), SoftRas's FlattenLoss without its ε terms.
// The topology is fixed at construction; value() takes the current vertices.
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace shape {

class MeshRegularizers {
 public:
  // F: a closed, consistently oriented manifold triangle mesh on n vertices (e.g. a validated template).
  // Throws shape::Error when an edge is not shared by exactly two faces.
  MeshRegularizers(int n, const Eigen::MatrixXi& F);

  // Returns the loss and ADDS weight · d(loss)/dV to grad (n×3) when grad is not null.
  double accumulate_laplacian(const Eigen::MatrixXd& V, double weight = 1.0,
                              Eigen::MatrixXd* grad = nullptr) const;
  double accumulate_flatten(const Eigen::MatrixXd& V, double weight = 1.0,
                            Eigen::MatrixXd* grad = nullptr) const;

 private:
  Eigen::SparseMatrix<double> L_;       // I − D⁻¹A
  std::vector<Eigen::Vector4i> edges_;  // shared edge (v0, v1), opposite vertices v2, v3
};

}  // namespace shape
