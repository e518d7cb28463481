#include "libshape/deform/untangle.h"

#include <algorithm>
#include <vector>

#include "libshape/core/error.h"
#include "libshape/eval/mesh_quality.h"

namespace shape {

UntangleResult untangle(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV,
                        const Eigen::VectorXi& mirror, const UntangleOptions& o, Eigen::MatrixXd& out) {
  const Eigen::Index n = V.rows();
  if (V.cols() != 3 || !V.allFinite() || templV.rows() != n || templV.cols() != 3 || !templV.allFinite())
    throw Error("untangle: V and templV must both be n×3 and finite");
  if (F.cols() != 3 || (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= n)))
    throw Error("untangle: F must be m×3 with indices into V");
  if (mirror.size() != 0 && (mirror.size() != n || mirror.minCoeff() < 0 || mirror.maxCoeff() >= n))
    throw Error("untangle: mirror must be empty or one entry in [0, n) per vertex");
  if (o.rounds < 0 || o.ring < 0 || o.grow_every < 0 || (o.rounds > 0 && o.grow_every == 0) ||
      !(o.step > 0 && o.step <= 1) || o.smooth_iterations < 1)
    throw Error("untangle: need rounds, ring ≥ 0, grow_every ≥ 1, step in (0, 1], smooth_iterations ≥ 1");
  std::vector<std::vector<int>> nbr(n);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) nbr[F(f, k)].push_back(F(f, (k + 1) % 3));  // each edge once per side
  out = V;
  UntangleResult r;
  std::vector<char> ever(n, 0);
  for (int round = 0;; ++round) {
    const std::vector<std::array<int, 2>> pairs = self_intersecting_pairs(out, F);
    const std::vector<int> flipped = flipped_faces(templV, out, F);
    if (round == 0)
      r.self_intersections_before = static_cast<int>(pairs.size()),
      r.flipped_before = static_cast<int>(flipped.size());
    r.self_intersections = static_cast<int>(pairs.size());
    r.flipped = static_cast<int>(flipped.size());
    if ((pairs.empty() && flipped.empty()) || round >= o.rounds) break;
    std::vector<char> in(n, 0);
    const auto add_face = [&](int f) {
      for (int k = 0; k < 3; ++k) in[F(f, k)] = 1;
    };
    for (const auto& p : pairs) add_face(p[0]), add_face(p[1]);
    for (int f : flipped) add_face(f);
    for (int g = 0; g < o.ring + round / o.grow_every; ++g) {
      const std::vector<char> seed = in;
      for (Eigen::Index v = 0; v < n; ++v)
        if (seed[v])
          for (int u : nbr[v]) in[u] = 1;
    }
    if (mirror.size() == n)
      for (Eigen::Index v = 0; v < n; ++v)
        if (in[v]) in[mirror[v]] = 1;
    std::vector<int> moved;
    for (Eigen::Index v = 0; v < n; ++v)
      if (in[v]) moved.push_back(static_cast<int>(v)), ever[v] = 1;
    Eigen::MatrixXd next = out;
    for (int it = 0; it < o.smooth_iterations; ++it) {
      for (int v : moved) {
        Eigen::RowVector3d mean = Eigen::RowVector3d::Zero();
        for (int u : nbr[v]) mean += out.row(u);
        mean /= static_cast<double>(nbr[v].size());
        next.row(v) = out.row(v) + o.step * (mean - out.row(v));
      }
      if (mirror.size() == n)
        for (int v : moved) {
          const int m = mirror[v];
          if (m == v) {
            next(v, 0) = 0;
          } else if (m > v) {
            next.row(m) = next.row(v);
            next(m, 0) = -next(v, 0);
          }
        }
      out = next;
    }
    ++r.rounds;
  }
  r.moved_vertices = static_cast<int>(std::count(ever.begin(), ever.end(), 1));
  return r;
}

}  // namespace shape
