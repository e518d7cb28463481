#pragma once
// Evaluation of a whole set of converted meshes against their CAD models (`shapekit eval`), cars in
// parallel: per-car figures, failures kept per car, and the set's mean and median.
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
};

struct EvalSummary {
  int evaluated = 0, failed = 0;
  ShapeEval mean, median;  // the real-valued figures, field by field over the evaluated cars; counts stay 0
  double wall_seconds = 0;
};

// Reads each pair's CAD and mesh, multiplies the mesh's coordinates by `scale` (GSNet's release: 1/0.35)
// and evaluates it (evaluate_conversion), cars spread over `threads` OpenMP threads (0: OpenMP's default).
// A car whose files cannot be read or evaluated is reported in its entry, the others go on. Results are in
// the order of `pairs` and do not depend on the thread count.
// Throws shape::Error when scale is not positive and finite or threads < 0.
std::vector<CarEvaluation> evaluate_pairs(const std::vector<MeshPair>& pairs, double scale, const EvalOptions& options,
                                          int threads = 0);

// Mean and median of every figure over the cars that were evaluated; wall_seconds is left to the caller.
EvalSummary summarize(const std::vector<CarEvaluation>& cars);

// JSON forms, for reports (`shapekit eval --json`): a summary holds the counts and, under "mean" and
// "median", the real-valued figures.
nlohmann::json to_json(const ShapeEval& e);
nlohmann::json to_json(const EvalSummary& s);
nlohmann::json to_json(const EvalOptions& o);

}  // namespace shape
