#include "libshape/landmarks/surface_points.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "libshape/core/error.h"
#include "libshape/render/pose_projection.h"

namespace shape {

void to_json(nlohmann::json& j, const SurfacePoint& p) {
  j = {{"face", p.face}, {"vertices", p.vertices}, {"weights", p.weights}};
}

void from_json(const nlohmann::json& j, SurfacePoint& p) {
  j.at("face").get_to(p.face);
  j.at("vertices").get_to(p.vertices);
  j.at("weights").get_to(p.weights);
}

SurfacePoint vertex_surface_point(const Eigen::MatrixXi& F, int v) {
  for (int f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) == v) {
        SurfacePoint p;
        p.face = f;
        p.vertices = {F(f, 0), F(f, 1), F(f, 2)};
        p.weights[c] = 1;
        return p;
      }
  throw Error("surface point: vertex " + std::to_string(v) + " is on no face");
}

namespace {

struct Candidates {
  Eigen::MatrixXi corners;  // m×3 vertex ids
  Eigen::MatrixXd weights;  // m×3
  std::vector<int> faces;   // m
};

// Grid points (i, j, s − i − j) / s on every face with a corner within `rings` edges of v, faces in id order.
Candidates candidates_around(const Eigen::MatrixXi& F, const std::vector<std::vector<int>>& vertex_faces,
                             int v, int rings, int s) {
  std::set<int> ring{v}, frontier{v};
  for (int r = 0; r < rings; ++r) {
    std::set<int> next;
    for (int x : frontier)
      for (int f : vertex_faces[x])
        for (int c = 0; c < 3; ++c)
          if (!ring.count(F(f, c))) next.insert(F(f, c));
    ring.insert(next.begin(), next.end());
    frontier = std::move(next);
  }
  std::set<int> faces;
  for (int x : ring) faces.insert(vertex_faces[x].begin(), vertex_faces[x].end());
  const int per_face = (s + 1) * (s + 2) / 2;
  Candidates c;
  c.corners.resize(faces.size() * per_face, 3);
  c.weights.resize(faces.size() * per_face, 3);
  Eigen::Index row = 0;
  for (int f : faces)
    for (int i = 0; i <= s; ++i)
      for (int j = 0; j <= s - i; ++j, ++row) {
        c.corners.row(row) = F.row(f);
        c.weights.row(row) << double(i) / s, double(j) / s, double(s - i - j) / s;
        c.faces.push_back(f);
      }
  return c;
}

// Σ over cars of min(error, cap) for every candidate; cameras: per car its mesh in camera coordinates.
Eigen::VectorXd truncated_costs(const Candidates& c, const std::vector<const Eigen::MatrixXd*>& cameras,
                                const std::vector<Eigen::Vector2d>& targets, const Intrinsics& K, double cap,
                                int keypoint) {
  Eigen::VectorXd cost = Eigen::VectorXd::Zero(c.corners.rows());
  Eigen::MatrixXd P(c.corners.rows(), 3);
  for (size_t i = 0; i < cameras.size(); ++i) {
    const Eigen::MatrixXd& C = *cameras[i];
    for (Eigen::Index m = 0; m < P.rows(); ++m)
      P.row(m) = c.weights(m, 0) * C.row(c.corners(m, 0)) + c.weights(m, 1) * C.row(c.corners(m, 1)) +
                 c.weights(m, 2) * C.row(c.corners(m, 2));
    const Eigen::MatrixXd uv = project_camera_points(P, K);
    for (Eigen::Index m = 0; m < P.rows(); ++m) {
      if (!(uv(m, 2) > 0))
        throw Error("surface points: a candidate for keypoint " + std::to_string(keypoint) +
                    " lies behind the camera (car " + std::to_string(i) + " of those labelling it)");
      cost(m) += std::min(std::hypot(uv(m, 0) - targets[i].x(), uv(m, 1) - targets[i].y()), cap);
    }
  }
  return cost;
}

}  // namespace

SurfacePointFit fit_surface_points(const CarMeshes& meshes, const std::vector<CarAnnotation>& cars,
                                   const Intrinsics& K, const std::vector<int>& landmarks,
                                   const SurfacePointOptions& options) {
  if (options.rings < 0) throw Error("surface points: rings must be ≥ 0");
  if (options.subdivisions < 1) throw Error("surface points: subdivisions must be ≥ 1");
  if (!(options.truncation_px > 0 && std::isfinite(options.truncation_px)))
    throw Error("surface points: truncation must be positive and finite");
  if (landmarks.size() != static_cast<size_t>(kNumCarKeypoints))
    throw Error("surface points: " + std::to_string(landmarks.size()) + " landmarks, expected " +
                std::to_string(kNumCarKeypoints));
  if (meshes.by_model.empty()) throw Error("surface points: no meshes");
  const Eigen::MatrixXi& F = meshes.by_model.begin()->second.F;
  const int n = meshes.vertex_count;
  for (const auto& [id, mesh] : meshes.by_model)
    if (mesh.F.rows() != F.rows() || mesh.F.cols() != 3 || mesh.F != F)
      throw Error("surface points: '" + mesh.file.string() + "' has other faces than '" +
                  meshes.by_model.begin()->second.file.string() + "' (the topology must be shared)");
  if (F.size() && (F.minCoeff() < 0 || F.maxCoeff() >= n))
    throw Error("surface points: a face names a vertex outside 0.." + std::to_string(n - 1));
  for (int k = 0; k < kNumCarKeypoints; ++k)
    if (landmarks[k] < -1 || landmarks[k] >= n)
      throw Error("surface points: landmark of keypoint " + std::to_string(k) + " is vertex " +
                  std::to_string(landmarks[k]) + ", outside 0.." + std::to_string(n - 1));
  std::vector<std::vector<int>> vertex_faces(n);
  for (int f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) vertex_faces[F(f, c)].push_back(f);

  std::vector<Eigen::MatrixXd> camera(cars.size());
  for (size_t i = 0; i < cars.size(); ++i) {
    const CarMesh* mesh = meshes.find(cars[i].model_id);
    if (!mesh)
      throw Error("surface points: annotation " + std::to_string(cars[i].id) + ": no mesh for model " +
                  std::to_string(cars[i].model_id));
    camera[i] = pose_to_camera(mesh->V, cars[i].pose);
  }

  SurfacePointFit fit;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  fit.points.resize(kNumCarKeypoints);
  fit.cost_px.assign(kNumCarKeypoints, nan);
  fit.vertex_cost_px.assign(kNumCarKeypoints, nan);
  fit.cars.assign(kNumCarKeypoints, 0);
  std::string failure;
  // Keypoints are fitted independently, each writing only its own entries.
#pragma omp parallel for schedule(dynamic)
  for (int k = 0; k < kNumCarKeypoints; ++k) {
    const int v = landmarks[k];
    if (v < 0) continue;
    try {
      std::vector<const Eigen::MatrixXd*> cams;
      std::vector<Eigen::Vector2d> targets;
      for (size_t i = 0; i < cars.size(); ++i)
        if (cars[i].labelled(k)) {
          cams.push_back(&camera[i]);
          targets.emplace_back(cars[i].keypoints(k, 0), cars[i].keypoints(k, 1));
        }
      fit.points[k] = vertex_surface_point(F, v);
      fit.cars[k] = static_cast<int>(cams.size());
      if (cams.empty()) continue;
      const Candidates c = candidates_around(F, vertex_faces, v, options.rings, options.subdivisions);
      const Eigen::VectorXd cost = truncated_costs(c, cams, targets, K, options.truncation_px, k);
      Eigen::Index best = 0;
      for (Eigen::Index m = 1; m < cost.size(); ++m)
        if (cost(m) < cost(best)) best = m;
      Candidates at_vertex;
      at_vertex.corners = Eigen::RowVector3i(v, v, v);
      at_vertex.weights = Eigen::RowVector3d(1, 0, 0);
      const double vertex_cost = truncated_costs(at_vertex, cams, targets, K, options.truncation_px, k)(0);
      fit.vertex_cost_px[k] = vertex_cost / cams.size();
      fit.cost_px[k] = cost(best) / cams.size();
      SurfacePoint& p = fit.points[k];
      p.face = c.faces[best];
      p.vertices = {c.corners(best, 0), c.corners(best, 1), c.corners(best, 2)};
      p.weights = {c.weights(best, 0), c.weights(best, 1), c.weights(best, 2)};
    } catch (const std::exception& e) {
#pragma omp critical
      if (failure.empty()) failure = e.what();
    }
  }
  if (!failure.empty()) throw Error(failure);
  return fit;
}

}  // namespace shape
