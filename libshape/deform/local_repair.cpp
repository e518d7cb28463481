#include "libshape/deform/local_repair.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "libshape/core/error.h"
#include "libshape/deform/adam.h"
#include "libshape/deform/defect_region.h"
#include "libshape/template/mirror_map.h"

namespace shape {

LocalRepairResult local_orientation_repair(const Eigen::MatrixXd& V0, const Eigen::MatrixXi& F,
                                           const Eigen::MatrixXd& templV, const Eigen::VectorXi& mirror,
                                           const LocalRepairOptions& o, const RoundObjective& objective,
                                           Eigen::MatrixXd& V) {
  const Eigen::Index n = V0.rows();
  if (V0.cols() != 3 || templV.rows() != n || templV.cols() != 3 || !V0.allFinite() || !templV.allFinite())
    throw Error("local_orientation_repair: the mesh and the template must be n×3 and finite");
  if (F.cols() != 3 || F.rows() == 0 || F.minCoeff() < 0 || F.maxCoeff() >= n)
    throw Error("local_orientation_repair: faces must be m×3 with indices in [0, n)");
  if (mirror.size() != 0 && (mirror.size() != n || mirror.minCoeff() < 0 || mirror.maxCoeff() >= n))
    throw Error("local_orientation_repair: the mirror map must be empty or have n entries in [0, n)");
  if (o.rounds < 0 || o.steps < 1 || o.rings < 0 || !(o.lr > 0) || !std::isfinite(o.lr) ||
      !(o.beta1 >= 0 && o.beta1 < 1) || !(o.beta2 >= 0 && o.beta2 < 1))
    throw Error(
        "local_orientation_repair: rounds and rings must be ≥ 0, steps ≥ 1, lr positive and finite, β in [0, "
        "1)");
  const std::vector<std::vector<int>> nbr = edge_neighbours(F, n);
  LocalRepairResult r;
  V = V0;
  Defects d = find_defects(V, F, templV);
  r.flipped_before = static_cast<int>(d.flipped.size());
  r.self_intersections_before = static_cast<int>(d.pairs.size());
  Adam adam(o.beta1, o.beta2);
  Eigen::MatrixXd G;
  for (int round = 0; d.count() > 0 && round < o.rounds; ++round) {
    const std::vector<int> moved = defect_region(F, d.faces(), nbr, o.rings, mirror);
    for (int it = 0; it < o.steps; ++it) {
      const double loss = objective(V, round, G);
      if (!std::isfinite(loss) || G.rows() != n || G.cols() != 3 || !G.allFinite())
        throw Error("local_orientation_repair: the objective or its gradient is not finite (loss " +
                    std::to_string(loss) + ")");
      symmetrize_gradient(mirror, G);
      Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, 3);
      for (int v : moved) g.row(v) = G.row(v);
      adam.step(V, g, o.lr);
      write_mirror_images(mirror, moved, V);
      ++r.steps;
    }
    ++r.rounds;
    d = find_defects(V, F, templV);
  }
  r.flipped = static_cast<int>(d.flipped.size());
  r.self_intersections = static_cast<int>(d.pairs.size());
  const VertexMoves moves = vertex_moves(V0, V);
  r.moved_vertices = moves.moved;
  r.max_displacement = moves.max_distance;
  return r;
}

std::string describe_repair(const LocalRepairResult& r) {
  if (r.rounds == 0) return "";
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "local repair: %d flipped faces, %d self-intersecting pairs -> %d, %d (%d vertices moved, at "
                "most %.4f m, %d rounds)",
                r.flipped_before, r.self_intersections_before, r.flipped, r.self_intersections,
                r.moved_vertices, r.max_displacement, r.rounds);
  return buf;
}

}  // namespace shape
