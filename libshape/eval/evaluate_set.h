#pragma once
// Evaluation of a whole set of converted meshes against their CAD models (`shapekit eval`), cars in
// parallel: per-car figures, failures kept per car, and the set's mean and median.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libshape/eval/evaluate_conversion.h"
#include "libshape/eval/match_meshes.h"

namespace shape {

struct CarEvaluation {
  MeshPair pair;
  std::optional<ShapeEval> result;  // empty when the car failed
  std::string error;                // why it failed (shape::Error's message)
  std::vector<ViewIoU> views;       // per evaluation view (eval/view_iou.h) when asked for, else empty
};

struct EvalSummary {
  int evaluated = 0, failed = 0;
  ShapeEval mean, median;  // the real-valued figures, field by field over the evaluated cars; counts stay 0
  // Over the cars where each count was made: how many, the total, and how many have any.
  int self_intersections_checked = 0, cars_with_self_intersections = 0;
  long self_intersections_total = 0;
  int flipped_checked = 0, cars_with_flipped_faces = 0;
  long flipped_faces_total = 0;
  double wall_seconds = 0;
};

// Reads a pair's CAD and mesh as the evaluation sees them: the CAD mapped to the canonical frame when a
// `shapekit deform` sidecar beside the mesh records one (mesh/prepare_cad.h, sidecar_frame), the mesh's
// coordinates multiplied by `scale` (GSNet's release: 1/0.35). cadV, cadF, V, F are overwritten.
// Throws shape::Error as read_mesh and sidecar_frame do.
void read_evaluated_pair(const MeshPair& pair, double scale, Eigen::MatrixXd& cadV, Eigen::MatrixXi& cadF,
                         Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads each pair (read_evaluated_pair) and evaluates it (evaluate_conversion), cars spread over `threads`
// OpenMP threads (0: OpenMP's default).
// With a template file (load_template), also counts each mesh's faces flipped against it; a mesh whose
// faces differ from the template's then fails. A car whose files cannot be read or evaluated is reported in
// its entry, the others go on. With per_view, each evaluated car's `views` holds its per-view records.
// Results are in the order of `pairs` and do not depend on the thread count.
// Throws shape::Error when scale is not positive and finite, threads < 0, or the template cannot be loaded.
std::vector<CarEvaluation> evaluate_pairs(const std::vector<MeshPair>& pairs, double scale,
                                          const EvalOptions& options, int threads = 0,
                                          const std::filesystem::path& template_path = {},
                                          bool per_view = false);

// Mean and median of every figure over the cars that were evaluated; wall_seconds is left to the caller.
EvalSummary summarize(const std::vector<CarEvaluation>& cars);

// JSON form of a summary, for reports (`shapekit eval --json`): the counts and, under "mean" and "median",
// the real-valued figures. ShapeEval's and EvalOptions' records: eval/eval_json.h.
nlohmann::json to_json(const EvalSummary& s);

}  // namespace shape
