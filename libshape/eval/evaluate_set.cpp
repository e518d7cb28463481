#include "libshape/eval/evaluate_set.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <utility>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "libshape/core/error.h"
#include "libshape/eval/mesh_quality.h"
#include "libshape/io/read_mesh.h"
#include "libshape/mesh/prepare_cad.h"
#include "libshape/template/load_template.h"

namespace shape {
namespace {

// The real-valued figures of ShapeEval, so that the summary and the JSON forms cannot miss one.
constexpr std::pair<const char*, double ShapeEval::*> kFigures[] = {
    {"iou", &ShapeEval::iou},           {"iou_min", &ShapeEval::iou_min},
    {"accuracy", &ShapeEval::accuracy}, {"completeness", &ShapeEval::completeness},
    {"chamfer", &ShapeEval::chamfer},   {"hausdorff95", &ShapeEval::hausdorff95},
    {"cad_area", &ShapeEval::cad_area}, {"cad_outer_area", &ShapeEval::cad_outer_area},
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

void read_evaluated_pair(const MeshPair& pair, double scale, Eigen::MatrixXd& cadV, Eigen::MatrixXi& cadF,
                         Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  read_mesh(pair.cad, cadV, cadF);
  if (const auto frame = sidecar_frame(pair.mesh)) apply_frame(*frame, cadV, cadV);
  read_mesh(pair.mesh, V, F);
  V *= scale;
}

std::vector<CarEvaluation> evaluate_pairs(const std::vector<MeshPair>& pairs, double scale,
                                          const EvalOptions& options, int threads,
                                          const std::filesystem::path& template_path, bool per_view) {
  if (!(scale > 0) || !std::isfinite(scale))
    throw Error("--scale must be positive and finite, got " + std::to_string(scale));
  if (threads < 0) throw Error("--threads must be non-negative, got " + std::to_string(threads));
  Eigen::MatrixXd templateV;
  Eigen::MatrixXi templateF;
  if (!template_path.empty()) load_template(template_path, templateV, templateF);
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
      read_evaluated_pair(pairs[i], scale, cadV, cadF, V, F);
      const bool check_flips = !template_path.empty();
      if (check_flips && (V.rows() != templateV.rows() || F.rows() != templateF.rows() || F != templateF))
        throw Error("'" + pairs[i].mesh.string() + "': its faces are not the template's (" +
                    template_path.string() + "), so flipped faces cannot be counted");
      cars[i].result = evaluate_conversion(cadV, cadF, V, F, options, per_view ? &cars[i].views : nullptr);
      if (check_flips) cars[i].result->flipped_faces = count_flipped_faces(templateV, V, F);
    } catch (const std::exception& e) {
      cars[i].error = e.what();
    }
  }
  return cars;
}

EvalSummary summarize(const std::vector<CarEvaluation>& cars) {
  EvalSummary s;
  for (const CarEvaluation& c : cars) {
    (c.result ? s.evaluated : s.failed)++;
    if (!c.result) continue;
    if (const auto n = c.result->self_intersections) {
      ++s.self_intersections_checked;
      s.self_intersections_total += *n;
      s.cars_with_self_intersections += *n > 0;
    }
    if (const auto n = c.result->flipped_faces) {
      ++s.flipped_checked;
      s.flipped_faces_total += *n;
      s.cars_with_flipped_faces += *n > 0;
    }
  }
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

nlohmann::json to_json(const EvalSummary& s) {
  return {{"evaluated", s.evaluated},
          {"failed", s.failed},
          {"wall_seconds", s.wall_seconds},
          {"self_intersections",
           {{"checked", s.self_intersections_checked},
            {"total", s.self_intersections_total},
            {"cars_with_any", s.cars_with_self_intersections}}},
          {"flipped_faces",
           {{"checked", s.flipped_checked},
            {"total", s.flipped_faces_total},
            {"cars_with_any", s.cars_with_flipped_faces}}},
          {"mean", figures_json(s.mean)},
          {"median", figures_json(s.median)}};
}

}  // namespace shape
