#include "libshape/deform/defect_region.h"

#include <algorithm>

#include "libshape/eval/mesh_quality.h"

namespace shape {

std::vector<int> Defects::faces() const {
  std::vector<int> out;
  for (const auto& p : pairs) out.push_back(p[0]), out.push_back(p[1]);
  out.insert(out.end(), flipped.begin(), flipped.end());
  return out;
}

Defects find_defects(const Eigen::MatrixXd& X, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV) {
  return {self_intersecting_pairs(X, F), flipped_faces(templV, X, F)};
}

std::vector<std::vector<int>> edge_neighbours(const Eigen::MatrixXi& F, Eigen::Index n) {
  std::vector<std::vector<int>> nbr(n);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) nbr[F(f, k)].push_back(F(f, (k + 1) % 3));
  return nbr;
}

std::vector<int> defect_region(const Eigen::MatrixXi& F, const std::vector<int>& faces,
                               const std::vector<std::vector<int>>& nbr, int rings,
                               const Eigen::VectorXi& mirror) {
  const auto n = static_cast<Eigen::Index>(nbr.size());
  std::vector<char> in(n, 0);
  for (int f : faces)
    for (int k = 0; k < 3; ++k) in[F(f, k)] = 1;
  for (int g = 0; g < rings; ++g) {
    const std::vector<char> seed = in;
    for (Eigen::Index v = 0; v < n; ++v)
      if (seed[v])
        for (int w : nbr[v]) in[w] = 1;
  }
  if (mirror.size() == n)
    for (Eigen::Index v = 0; v < n; ++v)
      if (in[v]) in[mirror[v]] = 1;
  std::vector<int> region;
  for (Eigen::Index v = 0; v < n; ++v)
    if (in[v]) region.push_back(static_cast<int>(v));
  return region;
}

VertexMoves vertex_moves(const Eigen::MatrixXd& before, const Eigen::MatrixXd& after) {
  VertexMoves m;
  for (Eigen::Index v = 0; v < before.rows(); ++v)
    if (after.row(v) != before.row(v)) {
      ++m.moved;
      m.max_distance = std::max(m.max_distance, (after.row(v) - before.row(v)).norm());
    }
  return m;
}

}  // namespace shape
