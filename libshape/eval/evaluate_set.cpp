#include "libshape/eval/evaluate_set.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "libshape/core/error.h"
#include "libshape/io/read_mesh.h"

namespace shape {
namespace {

// The real-valued figures of ShapeEval, so that the summary and the JSON forms cannot miss one.
constexpr std::pair<const char*, double ShapeEval::*> kFigures[] = {
    {"iou", &ShapeEval::iou},
    {"iou_min", &ShapeEval::iou_min},
    {"accuracy", &ShapeEval::accuracy},
    {"completeness", &ShapeEval::completeness},
    {"chamfer", &ShapeEval::chamfer},
    {"hausdorff95", &ShapeEval::hausdorff95},
    {"cad_area", &ShapeEval::cad_area},
    {"cad_outer_area", &ShapeEval::cad_outer_area},
    {"seconds", &ShapeEval::seconds},
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::json figures_json(const ShapeEval& e) {
  nlohmann::json j;
  for (const auto& [name, member] : kFigures) j[name] = e.*member;
  return j;
}

}  // namespace

std::vector<CarEvaluation> evaluate_pairs(const std::vector<MeshPair>& pairs, double scale, const EvalOptions& options,
                                          int threads) {
  if (!(scale > 0) || !std::isfinite(scale)) throw Error("--scale must be positive and finite, got " + std::to_string(scale));
  if (threads < 0) throw Error("--threads must be non-negative, got " + std::to_string(threads));
  int team = 1;
#ifdef _OPENMP
  team = threads > 0 ? threads : omp_get_max_threads();
#endif
  std::vector<CarEvaluation> cars(pairs.size());
  const int n = static_cast<int>(pairs.size());
#pragma omp parallel for schedule(dynamic) num_threads(team)
  for (int i = 0; i < n; ++i) {
    cars[i].pair = pairs[i];
    try {
      Eigen::MatrixXd cadV, V;
      Eigen::MatrixXi cadF, F;
      read_mesh(pairs[i].cad, cadV, cadF);
      read_mesh(pairs[i].mesh, V, F);
      V *= scale;
      cars[i].result = evaluate_conversion(cadV, cadF, V, F, options);
    } catch (const std::exception& e) {
      cars[i].error = e.what();
    }
  }
  return cars;
}

EvalSummary summarize(const std::vector<CarEvaluation>& cars) {
  EvalSummary s;
  for (const CarEvaluation& c : cars) (c.result ? s.evaluated : s.failed)++;
  if (s.evaluated == 0) return s;
  for (const auto& [name, member] : kFigures) {
    std::vector<double> v;
    for (const CarEvaluation& c : cars)
      if (c.result) v.push_back((*c.result).*member);
    double sum = 0;
    for (double x : v) sum += x;
    s.mean.*member = sum / static_cast<double>(v.size());
    s.median.*member = median(v);
  }
  return s;
}

nlohmann::json to_json(const ShapeEval& e) {
  nlohmann::json j = figures_json(e);
  j["mesh_samples"] = e.mesh_samples;
  j["cad_outer_samples"] = e.cad_outer_samples;
  return j;
}

nlohmann::json to_json(const EvalSummary& s) {
  return {{"evaluated", s.evaluated},
          {"failed", s.failed},
          {"wall_seconds", s.wall_seconds},
          {"mean", figures_json(s.mean)},
          {"median", figures_json(s.median)}};
}

nlohmann::json to_json(const EvalOptions& o) {
  return {{"views", o.views},
          {"resolution", o.resolution},
          {"camera_distance", o.camera_distance},
          {"viewing_angle_deg", o.viewing_angle_deg},
          {"phase", o.phase},
          {"visibility_views", o.visibility_views},
          {"visibility_resolution", o.visibility_resolution},
          {"depth_tolerance", o.depth_tolerance},
          {"mesh_samples", o.mesh_samples},
          {"cad_candidates", o.cad_candidates},
          {"seed", o.seed}};
}

}  // namespace shape
