#pragma once
// A landmark refined from its voted vertex to a point on the surface: fixed barycentric weights on one
// template face, the same face and weights on every car (the topology is shared), so a landmark stays a
// fixed linear map of the vertices (landmark_map.h) and the runtime's Jacobians stay linear.
//
// Why: the vote can only name a vertex, and the annotated point lies anywhere on the surface, up to half an
// edge (about 3 px on ApolloCar3D's images) from the nearest vertex. docs/landmarks.md measures the gain.
//
// Fit, per keypoint k with landmark vertex v: the candidates are the points of a barycentric grid with step
// 1/subdivisions on every face with a corner at most `rings` edges from v; a candidate's cost is the mean,
// over the cars that label k, of min(e, truncation_px), e the pixel distance between the projected candidate
// and the annotated keypoint (a truncated L1 cost: a mislabelled keypoint or a wrong pose costs at most
// truncation_px instead of pulling the point towards it). The cheapest candidate wins; equal costs go to the
// earlier face in id order, then the earlier grid point, so the fit is deterministic. v itself is a grid
// point, so the point's cost is never above the vertex's.
#include <array>
#include <vector>

#include <nlohmann/json.hpp>

#include "libshape/io/annotations.h"
#include "libshape/landmarks/car_meshes.h"

namespace shape {

struct SurfacePoint {
  int face = -1;                            // template face; −1: no point (the keypoint has no landmark)
  std::array<int, 3> vertices{-1, -1, -1};  // that face's corners, in the face's order
  std::array<double, 3> weights{0, 0, 0};   // barycentric, ≥ 0, summing to 1, on `vertices`
};
void to_json(nlohmann::json& j, const SurfacePoint& p);
// Throws nlohmann's exceptions on a missing key or a wrong type.
void from_json(const nlohmann::json& j, SurfacePoint& p);

struct SurfacePointOptions {
  bool enabled = true;    // fit surface points at all (`shapekit landmarks --no-surface-points` turns it off)
  int rings = 2;          // faces with a corner within this many edges of the voted vertex are searched
  int subdivisions = 12;  // barycentric grid step 1/subdivisions (12: under 0.1 of the edge, ~0.5 px)
  double truncation_px = 20;  // per-car cost cap (about 3 × the held-out median error)
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SurfacePointOptions, enabled, rings, subdivisions, truncation_px)

struct SurfacePointFit {
  std::vector<SurfacePoint> points;    // kNumCarKeypoints entries
  std::vector<double> cost_px;         // the point's cost; NaN where no car labels the keypoint
  std::vector<double> vertex_cost_px;  // the voted vertex's cost, the same measure; NaN likewise
  std::vector<int> cars;               // cars labelling the keypoint
};

// Fits the surface points of `landmarks` (kNumCarKeypoints vertex ids, −1 for none) on `cars` (drawable,
// select_drawable_cars) with intrinsics K. A keypoint that no car labels keeps its vertex (weight 1 on it,
// on the lowest-id face around it). Deterministic for any thread count. Throws shape::Error when `landmarks`
// has the wrong size or an id out of range, there is no mesh, the meshes' faces differ between models or
// name a vertex out of range, a vertex is on no face, a car's model has no mesh, a candidate lies behind a
// car's camera, rings < 0, subdivisions < 1 or truncation_px is not positive (or not finite).
SurfacePointFit fit_surface_points(const CarMeshes& meshes, const std::vector<CarAnnotation>& cars,
                                   const Intrinsics& K, const std::vector<int>& landmarks,
                                   const SurfacePointOptions& options = {});

// The point with weight 1 on vertex v: the lowest-id face of F having v as a corner. Throws shape::Error
// when no face has v.
SurfacePoint vertex_surface_point(const Eigen::MatrixXi& F, int v);

}  // namespace shape
