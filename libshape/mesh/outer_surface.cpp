#include "libshape/mesh/outer_surface.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "libshape/core/error.h"
#include "libshape/render/rasterize_faces.h"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace shape {

OuterSurface outer_surface(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                           const std::vector<Camera>& cameras, int resolution, int candidates,
                           std::uint64_t seed, double depth_tolerance) {
  if (cameras.empty()) throw Error("outer_surface: no cameras");
  if (resolution < 1)
    throw Error("outer_surface: resolution must be positive, got " + std::to_string(resolution));
  if (!(depth_tolerance >= 0)) throw Error("outer_surface: depth tolerance must be non-negative");
  OuterSurface out;
  out.candidates = candidates;
  const SurfaceSamples all = sample_surface(V, F, candidates, seed);  // validates V, F and candidates

  // Per-thread flags, OR-ed at the end: the result does not depend on the thread count or schedule.
  int threads = 1;
#ifdef _OPENMP
  threads = omp_in_parallel() ? 1 : omp_get_max_threads();
#endif
  std::vector<std::vector<char>> face_seen(threads, std::vector<char>(static_cast<size_t>(F.rows()), 0));
  std::vector<std::vector<char>> visible(threads, std::vector<char>(static_cast<size_t>(candidates), 0));
  std::vector<FaceBuffer> bufs(threads);
  const int n_views = static_cast<int>(cameras.size());
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (int v = 0; v < n_views; ++v) {
    int t = 0;
#ifdef _OPENMP
    t = omp_get_thread_num();
#endif
    FaceBuffer& buf = bufs[t];
    rasterize_faces(project_to_pixels(V, cameras[v], resolution, resolution), F, resolution, resolution, 1e-6,
                    buf);
    for (int f : buf.face)
      if (f >= 0) face_seen[t][f] = 1;
    const Eigen::MatrixXd P = project_to_pixels(all.points, cameras[v], resolution, resolution);
    for (int i = 0; i < candidates; ++i) {
      if (visible[t][i]) continue;
      const double x = std::floor(P(i, 0)), y = std::floor(P(i, 1));
      if (P(i, 2) <= 0 || x < 0 || y < 0 || x >= resolution || y >= resolution) continue;
      const size_t pixel = static_cast<size_t>(y) * resolution + static_cast<size_t>(x);
      if (buf.face[pixel] == all.faces(i) || buf.depth[pixel] >= P(i, 2) - depth_tolerance) visible[t][i] = 1;
    }
  }

  out.face_seen.assign(static_cast<size_t>(F.rows()), false);
  std::vector<int> kept;
  for (int t = 0; t < threads; ++t)
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      if (face_seen[t][f]) out.face_seen[f] = true;
  for (int i = 0; i < candidates; ++i)
    for (int t = 0; t < threads; ++t)
      if (visible[t][i]) {
        kept.push_back(i);
        break;
      }
  if (kept.empty()) throw Error("outer_surface: no part of the surface is visible from the cameras");
  out.samples.points.resize(static_cast<Eigen::Index>(kept.size()), 3);
  out.samples.faces.resize(static_cast<Eigen::Index>(kept.size()));
  for (size_t k = 0; k < kept.size(); ++k) {
    out.samples.points.row(k) = all.points.row(kept[k]);
    out.samples.faces(k) = all.faces(kept[k]);
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    out.total_area += 0.5 * (b - a).cross(c - a).norm();
  }
  out.area = out.total_area * static_cast<double>(kept.size()) / candidates;
  return out;
}

}  // namespace shape
