#pragma once
// Silhouette agreement of two meshes seen by the same cameras, ApolloCar3D's shape measure: the evaluation
// renders a converted mesh and its CAD model from fixed viewpoints and averages the per-view IoU.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "libshape/render/camera.h"

namespace shape {

// Pixel counts of one view: covered by both meshes, by the first only, by the second only.
struct SilhouetteOverlap {
  long both = 0, only_a = 0, only_b = 0;
};

// What covers each pixel of one view (the pixels silhouette_overlaps counts).
enum class SilhouettePixel : std::uint8_t { Neither = 0, OnlyA = 1, OnlyB = 2, Both = 3 };

// One camera's pixel labels, row-major resolution×resolution (row 0 at the top, as render/camera.h's
// pixels). Throws shape::Error when resolution < 1 or a mesh is malformed (as rasterize_faces).
std::vector<SilhouettePixel> silhouette_pixels(const Eigen::MatrixXd& Va, const Eigen::MatrixXi& Fa,
                                               const Eigen::MatrixXd& Vb, const Eigen::MatrixXi& Fb,
                                               const Camera& camera, int resolution);

// For each camera, the pixel counts of silhouette_ious below (its preconditions and throws).
std::vector<SilhouetteOverlap> silhouette_overlaps(const Eigen::MatrixXd& Va, const Eigen::MatrixXi& Fa,
                                                   const Eigen::MatrixXd& Vb, const Eigen::MatrixXi& Fb,
                                                   const std::vector<Camera>& cameras, int resolution);

// For each camera, |A ∩ B| / |A ∪ B| over the pixels of a resolution×resolution image, where A and B are
// the pixels whose centres the hard rasterizer (render/rasterize_faces.h) covers with a face of (Va, Fa)
// and of (Vb, Fb). Both meshes must be in the same frame as the cameras; faces reaching behind a camera are
// skipped as the rasterizer does.
// Throws shape::Error when resolution < 1, cameras is empty, a mesh is malformed (as rasterize_faces), or
// neither mesh covers a pixel in some view (the IoU is undefined there: the cameras do not frame the meshes).
std::vector<double> silhouette_ious(const Eigen::MatrixXd& Va, const Eigen::MatrixXi& Fa,
                                    const Eigen::MatrixXd& Vb, const Eigen::MatrixXi& Fb,
                                    const std::vector<Camera>& cameras, int resolution);

}  // namespace shape
