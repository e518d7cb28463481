#pragma once
// What the clustering compares: meshes as they are, or with position (and size) factored out.
#include <string>

#include <Eigen/Core>

namespace shape {

enum class ShapeNormalization {
  None,         // raw coordinates: position, size and shape all count
  Center,       // each mesh translated so its vertex centroid is the origin
  CenterScale,  // centred, then divided by its RMS vertex distance from the centroid (centroid size)
};

// Rows of X are meshes flattened as x0 y0 z0 x1 ...; returns them normalized. Throws shape::Error when
// X's column count is not a multiple of 3, or (CenterScale) a mesh has all vertices at one point.
Eigen::MatrixXd normalize_shapes(const Eigen::MatrixXd& X, ShapeNormalization how);

// "none", "center", "center-scale"; parse throws shape::Error on any other word.
std::string to_string(ShapeNormalization how);
ShapeNormalization parse_shape_normalization(const std::string& word);

}  // namespace shape
