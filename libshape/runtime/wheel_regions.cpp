#include "libshape/runtime/wheel_regions.h"
#include "libshape/core/car_keypoints.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/io/atomic_write.h"

namespace shape {

WheelRegions derive_wheel_regions(const Eigen::MatrixXd& reference, const Eigen::VectorXi& landmark_ids) {
  if (reference.cols() != 3 || reference.rows() == 0)
    throw Error("wheel regions: the reference shape must be n×3 with n > 0");
  if (landmark_ids.size() != static_cast<std::size_t>(kNumCarKeypoints))
    throw Error("wheel regions: need ApolloCar3D's " + std::to_string(kNumCarKeypoints) + " landmarks, got " +
                std::to_string(landmark_ids.size()));
  const int n = static_cast<int>(reference.rows());
  auto vertex_of = [&](int keypoint) {
    const int id = landmark_ids(keypoint);
    if (id < 0 || id >= n)
      throw Error("wheel regions: landmark " + std::to_string(keypoint) + " is vertex " + std::to_string(id) +
                  ", outside 0.." + std::to_string(n - 1));
    return id;
  };
  std::array<double, 4> radii;
  for (int w = 0; w < 4; ++w)
    radii[w] = (reference.row(vertex_of(WheelRegions::rim_keypoints[w])) -
                reference.row(vertex_of(WheelRegions::centre_keypoints[w])))
                   .norm();
  std::sort(radii.begin(), radii.end());
  WheelRegions regions;
  regions.radius = 0.5 * (radii[1] + radii[2]);
  regions.num_vertices = n;
  if (!(regions.radius > 0))
    throw Error(
        "wheel regions: the wheel centre and rim landmarks coincide, so no wheel radius can be derived");
  // Axles pair left front with right front (0, 3) and left rear with right rear (1, 2).
  std::array<Eigen::RowVector3d, 4> centres;
  const Eigen::RowVector3d mirror(-1, 1, 1);
  for (auto [l, r] : {std::pair{0, 3}, std::pair{1, 2}}) {
    const Eigen::RowVector3d left = reference.row(vertex_of(WheelRegions::centre_keypoints[l]));
    const Eigen::RowVector3d right = reference.row(vertex_of(WheelRegions::centre_keypoints[r]));
    centres[l] = 0.5 * (left + right.cwiseProduct(mirror));
    centres[r] = centres[l].cwiseProduct(mirror);
  }
  for (int w = 0; w < 4; ++w) {
    for (int i = 0; i < n; ++i)
      if ((reference.row(i) - centres[w]).norm() <= regions.radius) regions.vertices[w].push_back(i);
    if (regions.vertices[w].empty())
      throw Error(std::string("wheel regions: no vertex within the wheel radius of the ") +
                  WheelRegions::names[w] + " wheel centre");
  }
  return regions;
}

WheelRegions read_wheel_regions(const std::filesystem::path& path, int num_vertices) {
  const std::string name = "'" + path.string() + "'";
  std::ifstream in(path);
  if (!in) throw Error(name + ": cannot be opened for reading");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    throw Error(name + ": not valid JSON (" + e.what() + ")");
  }
  WheelRegions regions;
  try {
    regions.num_vertices = j.at("num_vertices").get<int>();
    regions.radius = j.at("radius").get<double>();
    const auto& wheels = j.at("wheels");
    if (!wheels.is_array() || wheels.size() != 4) throw Error(name + ": 'wheels' must list the four wheels");
    for (int w = 0; w < 4; ++w) {
      if (wheels[w].at("name").get<std::string>() != WheelRegions::names[w])
        throw Error(name + ": wheel " + std::to_string(w) + " must be '" + WheelRegions::names[w] + "'");
      regions.vertices[w] = wheels[w].at("vertices").get<std::vector<int>>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(name + ": malformed wheel record (" + e.what() + ")");
  }
  if (regions.num_vertices != num_vertices)
    throw Error(name + ": made for " + std::to_string(regions.num_vertices) + " vertices, the bundle has " +
                std::to_string(num_vertices));
  for (int w = 0; w < 4; ++w) {
    auto& ids = regions.vertices[w];
    if (ids.empty()) throw Error(name + ": wheel '" + WheelRegions::names[w] + "' has no vertices");
    for (int id : ids)
      if (id < 0 || id >= num_vertices)
        throw Error(name + ": wheel '" + WheelRegions::names[w] + "' names vertex " + std::to_string(id) +
                    ", outside 0.." + std::to_string(num_vertices - 1));
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  }
  return regions;
}

void write_wheel_regions(const std::filesystem::path& path, const WheelRegions& regions) {
  nlohmann::json j;
  j["format"] = "shapekit wheel regions 1";
  j["derivation"] =
      "vertices within 'radius' of each wheel centre on the average cluster mean; centres = the wheel-centre "
      "landmarks (ApolloCar3D keypoints 7, 20, 37, 50) symmetrized in x per axle; radius = median over the "
      "wheels of |rim landmark (6, 21, 36, 51) - centre landmark|";
  j["num_vertices"] = regions.num_vertices;
  j["radius"] = regions.radius;
  j["wheels"] = nlohmann::json::array();
  for (int w = 0; w < 4; ++w)
    j["wheels"].push_back({{"name", WheelRegions::names[w]},
                           {"centre_keypoint", WheelRegions::centre_keypoints[w]},
                           {"rim_keypoint", WheelRegions::rim_keypoints[w]},
                           {"vertices", regions.vertices[w]}});
  write_text_atomically(path, j.dump(1) + "\n");
}

Eigen::Matrix<double, 4, 3> wheel_centroids(const Eigen::MatrixXd& V, const WheelRegions& regions) {
  if (V.rows() != regions.num_vertices || V.cols() != 3)
    throw Error("wheel centroids: the mesh must be " + std::to_string(regions.num_vertices) + "×3, got " +
                std::to_string(V.rows()) + "×" + std::to_string(V.cols()));
  Eigen::Matrix<double, 4, 3> C = Eigen::Matrix<double, 4, 3>::Zero();
  for (int w = 0; w < 4; ++w) {
    for (int id : regions.vertices[w]) C.row(w) += V.row(id);
    C.row(w) /= static_cast<double>(regions.vertices[w].size());
  }
  return C;
}

}  // namespace shape
