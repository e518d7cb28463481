#include "libshape/template/mirror_map.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <vector>

#include "libshape/core/error.h"

namespace shape {
namespace {

// A face as its vertex cycle rotated to start at the smallest index: two faces are the same oriented
// triangle exactly when their keys are equal.
std::array<int, 3> cycle_key(int a, int b, int c) {
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}

}  // namespace

MirrorMap mirror_map(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, double tolerance) {
  if (V.rows() == 0 || V.cols() != 3) throw Error("mirror map: the mesh has no vertices (or not 3 columns)");
  if (!V.allFinite()) throw Error("mirror map: a vertex coordinate is not finite");
  if (F.size() > 0 && (F.cols() != 3 || F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw Error("mirror map: a face index is outside the vertex range");
  if (!(tolerance > 0 && tolerance < 0.5))
    throw Error("mirror map: tolerance " + std::to_string(tolerance) + " is not in (0, 0.5)");

  MirrorMap out;
  const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  out.plane_x = 0.5 * (lo.x() + hi.x());
  const double diag = (hi - lo).norm(), tol = tolerance * (diag > 0 ? diag : 1.0);
  const int n = static_cast<int>(V.rows());

  // Vertices sorted by y: a mirror image has the same y, so each search scans a window of width 2·tol.
  std::vector<int> by_y(n);
  std::iota(by_y.begin(), by_y.end(), 0);
  std::sort(by_y.begin(), by_y.end(),
            [&](int a, int b) { return V(a, 1) < V(b, 1) || (V(a, 1) == V(b, 1) && a < b); });
  std::vector<double> ys(n);
  for (int k = 0; k < n; ++k) ys[k] = V(by_y[k], 1);

  Eigen::VectorXi map = Eigen::VectorXi::Constant(n, -1);
  int ambiguous = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::RowVector3d t(2 * out.plane_x - V(i, 0), V(i, 1), V(i, 2));
    int found = -1, count = 0;
    double best = INFINITY;
    for (auto it = std::lower_bound(ys.begin(), ys.end(), t.y() - tol); it != ys.end() && *it <= t.y() + tol;
         ++it) {
      const int j = by_y[static_cast<size_t>(it - ys.begin())];
      const double d = (V.row(j) - t).norm();
      if (d <= tol) {
        ++count;
        if (d < best) best = d, found = j;
      }
    }
    if (count == 1) {
      map(i) = found;
      out.max_error = std::max(out.max_error, best / (diag > 0 ? diag : 1.0));
    } else {
      ++out.unmatched_vertices;
      ambiguous += count > 1;
    }
  }
  if (out.unmatched_vertices > 0) {
    out.reason = std::to_string(out.unmatched_vertices) + " of " + std::to_string(n) +
                 " vertices have no mirror image about x = " + std::to_string(out.plane_x) +
                 (ambiguous ? " (" + std::to_string(ambiguous) + " with several candidates)" : "") +
                 " within " + std::to_string(tolerance) + " of the bounding-box diagonal";
    out.max_error = 0;
    return out;
  }
  for (int i = 0; i < n; ++i)
    if (map(map(i)) != i) {
      out.reason = "the vertex mirror map is not an involution (vertex " + std::to_string(i) + ")";
      out.max_error = 0;
      return out;
    }

  std::map<std::array<int, 3>, int> faces;
  for (int f = 0; f < F.rows(); ++f) faces.emplace(cycle_key(F(f, 0), F(f, 1), F(f, 2)), f);
  Eigen::VectorXi face_map(F.rows());
  for (int f = 0; f < F.rows(); ++f) {
    auto it = faces.find(cycle_key(map(F(f, 0)), map(F(f, 2)), map(F(f, 1))));
    face_map(f) = it == faces.end() ? -1 : it->second;
    out.unmatched_faces += it == faces.end();
  }
  out.vertex = map;
  out.face = face_map;
  out.on_plane = static_cast<int>((map.array() == Eigen::VectorXi::LinSpaced(n, 0, n - 1).array()).count());
  return out;
}

double mirror_asymmetry(const Eigen::MatrixXd& V, const Eigen::VectorXi& map, double plane_x) {
  if (map.size() != V.rows())
    throw Error("mirror asymmetry: the map has " + std::to_string(map.size()) + " entries for " +
                std::to_string(V.rows()) + " vertices");
  if (map.size() == 0) return 0;
  if (map.minCoeff() < 0 || map.maxCoeff() >= V.rows())
    throw Error("mirror asymmetry: a map entry is outside the vertex range");
  double sum = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::RowVector3d t(2 * plane_x - V(i, 0), V(i, 1), V(i, 2));
    sum += (V.row(map(i)) - t).norm();
  }
  return sum / static_cast<double>(V.rows());
}

void write_mirror_images(const Eigen::VectorXi& map, const std::vector<int>& vertices, Eigen::MatrixXd& X) {
  if (map.size() != X.rows()) return;
  for (int v : vertices) {
    const int a = std::min(v, map[v]), b = std::max(v, map[v]);
    if (a == b) {
      X(a, 0) = 0;
    } else {
      X.row(b) << -X(a, 0), X(a, 1), X(a, 2);
    }
  }
}

void symmetrize_gradient(const Eigen::VectorXi& map, Eigen::MatrixXd& G) {
  if (map.size() != G.rows()) return;
  const Eigen::MatrixXd g = G;
  for (Eigen::Index v = 0; v < G.rows(); ++v) {
    const int m = map[v];
    G(v, 0) = m == v ? 0.0 : 0.5 * (g(v, 0) - g(m, 0));
    G(v, 1) = 0.5 * (g(v, 1) + g(m, 1));
    G(v, 2) = 0.5 * (g(v, 2) + g(m, 2));
  }
}

}  // namespace shape
