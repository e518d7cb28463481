#include "libshape/landmarks/landmark_error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "libshape/core/error.h"
#include "libshape/render/pose_projection.h"

namespace shape {

LandmarkError landmark_reprojection_error(const std::vector<int>& landmarks, const CarMeshes& meshes,
                                          const std::vector<CarAnnotation>& cars, const Intrinsics& K) {
  if (landmarks.size() != static_cast<size_t>(kNumCarKeypoints))
    throw Error("landmark table has " + std::to_string(landmarks.size()) + " entries, expected " +
                std::to_string(kNumCarKeypoints));
  for (int k = 0; k < kNumCarKeypoints; ++k)
    if (landmarks[k] < -1 || landmarks[k] >= meshes.vertex_count)
      throw Error("landmark of keypoint " + std::to_string(k) + " is vertex " + std::to_string(landmarks[k]) +
                  ", out of range of the " + std::to_string(meshes.vertex_count) + "-vertex meshes");
  return landmark_reprojection_error(vertex_landmark_map(landmarks, meshes.vertex_count), meshes, cars, K);
}

LandmarkError landmark_reprojection_error(const LandmarkMap& L, const CarMeshes& meshes,
                                          const std::vector<CarAnnotation>& cars, const Intrinsics& K) {
  if (L.rows() != kNumCarKeypoints || L.cols() != meshes.vertex_count)
    throw Error("landmark map is " + std::to_string(L.rows()) + "×" + std::to_string(L.cols()) +
                ", expected " + std::to_string(kNumCarKeypoints) + "×" + std::to_string(meshes.vertex_count));
  LandmarkError out;
  out.keypoint_mean_px.assign(kNumCarKeypoints, 0.0);
  out.keypoint_count.assign(kNumCarKeypoints, 0);
  std::vector<double> errors;
  long long within = 0;
  for (const CarAnnotation& car : cars) {
    const CarMesh* mesh = meshes.find(car.model_id);
    if (!mesh)
      throw Error("annotation " + std::to_string(car.id) + ": no mesh for model " +
                  std::to_string(car.model_id));
    bool measured = false;
    for (int k = 0; k < kNumCarKeypoints; ++k) {
      if (!car.labelled(k)) continue;
      if (L.outerIndexPtr()[k] == L.outerIndexPtr()[k + 1])
        throw Error("keypoint " + std::to_string(k) + " has no landmark but annotation " +
                    std::to_string(car.id) + " labels it");
      const Eigen::MatrixXd p = project_posed(L.row(k) * mesh->V, car.pose, K);
      if (!(p(0, 2) > 0))
        throw Error("annotation " + std::to_string(car.id) + ": landmark of keypoint " + std::to_string(k) +
                    " lies behind the camera");
      const double e = std::hypot(p(0, 0) - car.keypoints(k, 0), p(0, 1) - car.keypoints(k, 1));
      errors.push_back(e);
      within += e <= 0.05 * car.bbox_size() ? 1 : 0;
      out.keypoint_mean_px[k] += e;
      ++out.keypoint_count[k];
      measured = true;
    }
    out.cars += measured ? 1 : 0;
  }
  for (int k = 0; k < kNumCarKeypoints; ++k)
    out.keypoint_mean_px[k] = out.keypoint_count[k] ? out.keypoint_mean_px[k] / out.keypoint_count[k]
                                                    : std::numeric_limits<double>::quiet_NaN();
  out.count = static_cast<long long>(errors.size());
  if (errors.empty()) return out;
  double sum = 0;
  for (double e : errors) sum += e;
  out.mean_px = sum / errors.size();
  out.within_5pct = static_cast<double>(within) / errors.size();
  const size_t mid = errors.size() / 2;
  std::nth_element(errors.begin(), errors.begin() + mid, errors.end());
  out.median_px = errors[mid];
  if (errors.size() % 2 == 0)
    out.median_px = 0.5 * (out.median_px + *std::max_element(errors.begin(), errors.begin() + mid));
  return out;
}

}  // namespace shape
