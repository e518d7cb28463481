#include "libshape/landmarks/landmark_map.h"

#include <cmath>
#include <string>

#include "libshape/core/error.h"
#include "libshape/io/annotations.h"

namespace shape {

namespace {

void check_count(size_t count) {
  if (count != static_cast<size_t>(kNumCarKeypoints))
    throw Error("landmark map: " + std::to_string(count) + " landmarks, expected " +
                std::to_string(kNumCarKeypoints));
}

void check_vertex(int k, int v, int n) {
  if (v < 0 || v >= n)
    throw Error("landmark map: keypoint " + std::to_string(k) + " names vertex " + std::to_string(v) +
                ", outside 0.." + std::to_string(n - 1));
}

}  // namespace

LandmarkMap vertex_landmark_map(const std::vector<int>& landmarks, int n) {
  check_count(landmarks.size());
  std::vector<Eigen::Triplet<double>> t;
  for (int k = 0; k < kNumCarKeypoints; ++k) {
    if (landmarks[k] == -1) continue;
    check_vertex(k, landmarks[k], n);
    t.emplace_back(k, landmarks[k], 1.0);
  }
  LandmarkMap L(kNumCarKeypoints, n);
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

LandmarkMap surface_landmark_map(const std::vector<SurfacePoint>& points, int n) {
  check_count(points.size());
  std::vector<Eigen::Triplet<double>> t;
  for (int k = 0; k < kNumCarKeypoints; ++k) {
    const SurfacePoint& p = points[k];
    if (p.face == -1) continue;
    double sum = 0;
    for (int c = 0; c < 3; ++c) {
      check_vertex(k, p.vertices[c], n);
      if (!(p.weights[c] >= 0 && std::isfinite(p.weights[c])))
        throw Error("landmark map: keypoint " + std::to_string(k) + " has a negative or non-finite weight");
      sum += p.weights[c];
      // Corners repeated (a degenerate face) add up, which is what L·V means for them.
      if (p.weights[c] != 0) t.emplace_back(k, p.vertices[c], p.weights[c]);
    }
    if (std::abs(sum - 1) > 1e-9)
      throw Error("landmark map: keypoint " + std::to_string(k) + "'s weights sum to " + std::to_string(sum) +
                  ", not 1");
  }
  LandmarkMap L(kNumCarKeypoints, n);
  L.setFromTriplets(t.begin(), t.end());
  return L;
}

}  // namespace shape
