#include "libshape/eval/evaluate_conversion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "libshape/core/error.h"
#include "libshape/eval/mesh_quality.h"
#include "libshape/eval/point_mesh_distance.h"
#include "libshape/eval/silhouette_iou.h"
#include "libshape/io/read_mesh.h"
#include "libshape/mesh/outer_surface.h"
#include "libshape/mesh/sample_surface.h"
#include "libshape/render/camera.h"

namespace shape {
namespace {

// Linear interpolation between order statistics (numpy's default percentile).
double percentile(const Eigen::VectorXd& values, double q) {
  std::vector<double> v(values.data(), values.data() + values.size());
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

CadFraming cad_framing(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF) {
  // The bounding box over the vertices the faces use: stray unreferenced vertices do not move it.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Constant(-INFINITY);
  for (Eigen::Index f = 0; f < cadF.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(cadV.row(cadF(f, k)).transpose());
      hi = hi.cwiseMax(cadV.row(cadF(f, k)).transpose());
    }
  CadFraming r{0.5 * (lo + hi), 0.5 * (hi - lo).norm()};
  if (!(r.radius > 0) || !std::isfinite(r.radius)) throw Error("the CAD's bounding box has zero extent");
  return r;
}

std::vector<Camera> cameras_around(const CadFraming& framing, int n, const EvalOptions& o) {
  std::vector<Camera> cams =
      sphere_cameras(n, o.camera_distance * framing.radius, o.viewing_angle_deg, o.phase);
  for (Camera& c : cams) c.eye += framing.centre;
  return cams;
}

void validate_eval_options(const EvalOptions& o) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw Error("evaluate_conversion: option " + what);
  };
  require(o.views >= 1, "views must be at least 1");
  require(o.resolution >= 1, "resolution must be positive");
  require(o.resolution <= 8192, "resolution must be at most 8192");
  require(o.camera_distance > 1 && std::isfinite(o.camera_distance),
          "camera_distance must exceed 1 (the cameras would be inside the CAD's bounding sphere)");
  require(o.viewing_angle_deg > 0 && o.viewing_angle_deg < 90, "viewing_angle_deg must be in (0, 90)");
  require(o.phase >= 0 && o.phase < 1, "phase must be in [0, 1)");
  require(o.visibility_views >= 1, "visibility_views must be at least 1");
  require(o.visibility_resolution >= 1, "visibility_resolution must be positive");
  require(o.visibility_resolution <= 8192, "visibility_resolution must be at most 8192");
  require(o.depth_tolerance >= 0 && std::isfinite(o.depth_tolerance),
          "depth_tolerance must be finite and non-negative");
  require(o.mesh_samples >= 1, "mesh_samples must be at least 1");
  require(o.cad_candidates >= 1, "cad_candidates must be at least 1");
}

ShapeEval evaluate_conversion(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF,
                              const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const EvalOptions& options,
                              std::vector<ViewIoU>* views) {
  const auto start = std::chrono::steady_clock::now();
  validate_eval_options(options);
  validate_mesh_data(cadV, cadF, "CAD mesh");
  validate_mesh_data(V, F, "converted mesh");

  const CadFraming framing = cad_framing(cadV, cadF);
  const Eigen::Vector3d& centre = framing.centre;
  const double radius = framing.radius;

  ShapeEval r;
  const std::vector<Camera> iou_cameras = cameras_around(framing, options.views, options);
  const std::vector<SilhouetteOverlap> overlaps =
      silhouette_overlaps(V, F, cadV, cadF, iou_cameras, options.resolution);
  const std::vector<ViewIoU> per_view = view_ious(iou_cameras, centre, overlaps);
  std::vector<double> ious;
  for (const ViewIoU& w : per_view) ious.push_back(w.iou);
  if (views) *views = per_view;
  r.iou = std::accumulate(ious.begin(), ious.end(), 0.0) / static_cast<double>(ious.size());
  r.iou_min = *std::min_element(ious.begin(), ious.end());

  const OuterSurface outer = outer_surface(
      cadV, cadF, cameras_around(framing, options.visibility_views, options), options.visibility_resolution,
      options.cad_candidates, options.seed, options.depth_tolerance * radius);
  const SurfaceSamples mesh_points = sample_surface(V, F, options.mesh_samples, options.seed + 1);
  const Eigen::VectorXd to_cad = point_mesh_distances(mesh_points.points, cadV, cadF, outer.face_seen);
  const Eigen::VectorXd to_mesh = point_mesh_distances(outer.samples.points, V, F);
  r.accuracy = to_cad.mean();
  r.completeness = to_mesh.mean();
  r.chamfer = 0.5 * (r.accuracy + r.completeness);
  r.hausdorff95 = std::max(percentile(to_cad, 0.95), percentile(to_mesh, 0.95));
  r.mesh_samples = static_cast<int>(mesh_points.points.rows());
  r.cad_outer_samples = static_cast<int>(outer.samples.points.rows());
  r.cad_outer_area = outer.area;
  r.cad_area = outer.total_area;
  try {
    r.self_intersections = count_self_intersections(V, F);
  } catch (const Error&) {
    // Not a manifold surface mesh (a triangle soup given as the converted mesh): the count is undefined.
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace shape
