#pragma once
// The start shape of a second conversion pass (DeformInit::Shape, `shapekit deform --init-mesh`): the mean
// of a set's converted meshes, each first centred on its bounding box and scaled per axis to the unit box,
// so every car weighs alike whatever its size. A second pass from it starts every car from one car-shaped
// layout of the vertices instead of an ellipsoid, which is what makes vertex i land on the same part of
// every car (docs/conversion.md, "Second pass from the set's mean").
#include <string>
#include <vector>

#include <Eigen/Core>

namespace shape {

// meshes: k ≥ 1 vertex matrices, each n×3 with the same n, finite, with a box of non-zero extent on every
// axis. mean (n×3, overwritten): Σ_j (V_j − centre_j) / extent_j / k, inside [−0.5, 0.5]³.
// names: empty, or one name per mesh (e.g. its file) for the messages.
// Throws shape::Error when meshes is empty, names is neither empty nor one per mesh, a matrix is not n×3
// with the first one's n, is not finite, or its box is flat on an axis (the message names the mesh, or
// gives its index without names).
void mean_box_shape(const std::vector<Eigen::MatrixXd>& meshes, Eigen::MatrixXd& mean,
                    const std::vector<std::string>& names = {});

}  // namespace shape
