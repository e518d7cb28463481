#pragma once
// Which vertices of a posed mesh the camera sees: a depth test against the mesh's own z-buffer.
#include <vector>

#include <Eigen/Core>

namespace shape {

// P: n×3 (u, v, Z) from project_posed (pixels, camera depth); F: the mesh's faces; width × height: the image.
// A vertex is visible when it lies in front of the camera, inside the image, and its depth is at most the
// z-buffer's depth at its pixel plus `depth_tolerance` (in the units of Z, metres); an uncovered pixel (a
// vertex exactly on the silhouette whose pixel centre no face covers) counts as unoccluded. The z-buffer is
// rasterize_faces at full resolution over the mesh's image bounding box only, so cost follows the car's size
// on screen, not the image's. Throws shape::Error on P not n×3, a face index out of range, a non-positive
// image size, or a negative tolerance.
std::vector<bool> visible_vertices(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height,
                                   double depth_tolerance);

}  // namespace shape
