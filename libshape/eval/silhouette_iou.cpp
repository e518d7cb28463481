#include "libshape/eval/silhouette_iou.h"

#include <string>

#include "libshape/core/error.h"
#include "libshape/render/rasterize_faces.h"

namespace shape {

std::vector<SilhouettePixel> silhouette_pixels(const Eigen::MatrixXd& Va, const Eigen::MatrixXi& Fa,
                                               const Eigen::MatrixXd& Vb, const Eigen::MatrixXi& Fb,
                                               const Camera& camera, int resolution) {
  if (resolution < 1)
    throw Error("silhouette_pixels: resolution must be positive, got " + std::to_string(resolution));
  if (Va.cols() != 3 || Vb.cols() != 3) throw Error("silhouette_pixels: vertices must be n×3");
  const FaceBuffer a =
      rasterize_faces(project_to_pixels(Va, camera, resolution, resolution), Fa, resolution, resolution);
  const FaceBuffer b =
      rasterize_faces(project_to_pixels(Vb, camera, resolution, resolution), Fb, resolution, resolution);
  std::vector<SilhouettePixel> pixels(a.face.size());
  for (size_t i = 0; i < pixels.size(); ++i)
    pixels[i] = static_cast<SilhouettePixel>((a.face[i] >= 0 ? 1 : 0) | (b.face[i] >= 0 ? 2 : 0));
  return pixels;
}

std::vector<SilhouetteOverlap> silhouette_overlaps(const Eigen::MatrixXd& Va, const Eigen::MatrixXi& Fa,
                                                   const Eigen::MatrixXd& Vb, const Eigen::MatrixXi& Fb,
                                                   const std::vector<Camera>& cameras, int resolution) {
  if (cameras.empty()) throw Error("silhouette_ious: no cameras");
  const int n = static_cast<int>(cameras.size());
  std::vector<SilhouetteOverlap> overlap(cameras.size());
  std::string error;
#pragma omp parallel for schedule(dynamic)
  for (int v = 0; v < n; ++v) {
    try {
      SilhouetteOverlap& o = overlap[v];
      for (const SilhouettePixel p : silhouette_pixels(Va, Fa, Vb, Fb, cameras[v], resolution)) {
        o.both += p == SilhouettePixel::Both;
        o.only_a += p == SilhouettePixel::OnlyA;
        o.only_b += p == SilhouettePixel::OnlyB;
      }
    } catch (const Error& e) {
#pragma omp critical(silhouette_ious_error)
      if (error.empty()) error = e.what();
    }
  }
  if (!error.empty()) throw Error(error);
  for (int v = 0; v < n; ++v)
    if (overlap[v].both + overlap[v].only_a + overlap[v].only_b == 0)
      throw Error("silhouette_ious: neither mesh covers a pixel in view " + std::to_string(v));
  return overlap;
}

std::vector<double> silhouette_ious(const Eigen::MatrixXd& Va, const Eigen::MatrixXi& Fa,
                                    const Eigen::MatrixXd& Vb, const Eigen::MatrixXi& Fb,
                                    const std::vector<Camera>& cameras, int resolution) {
  const std::vector<SilhouetteOverlap> overlap = silhouette_overlaps(Va, Fa, Vb, Fb, cameras, resolution);
  std::vector<double> iou(overlap.size());
  for (size_t v = 0; v < overlap.size(); ++v)
    iou[v] = static_cast<double>(overlap[v].both) /
             static_cast<double>(overlap[v].both + overlap[v].only_a + overlap[v].only_b);
  return iou;
}

}  // namespace shape
