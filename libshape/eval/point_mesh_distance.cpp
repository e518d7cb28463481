#include "libshape/eval/point_mesh_distance.h"

#include <cmath>
#include <string>
#include <vector>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include "libshape/core/error.h"

namespace shape {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Triangle = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

}  // namespace

Eigen::VectorXd point_mesh_distances(const Eigen::MatrixXd& P, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                     const std::vector<bool>& use_face) {
  if (P.cols() != 3 || V.cols() != 3 || F.cols() != 3)
    throw Error("point_mesh_distances: points, vertices and faces must have 3 columns");
  if (!use_face.empty() && use_face.size() != static_cast<size_t>(F.rows()))
    throw Error("point_mesh_distances: use_face has " + std::to_string(use_face.size()) + " entries for " +
                std::to_string(F.rows()) + " faces");
  std::vector<Triangle> triangles;
  triangles.reserve(static_cast<size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw Error("point_mesh_distances: face " + std::to_string(f) + " has an index out of range");
    if (!use_face.empty() && !use_face[f]) continue;
    const auto p = [&](int k) { return Kernel::Point_3(V(F(f, k), 0), V(F(f, k), 1), V(F(f, k), 2)); };
    Triangle t(p(0), p(1), p(2));
    if (t.squared_area() > 0) triangles.push_back(t);
  }
  if (triangles.empty()) throw Error("point_mesh_distances: no face of positive area to measure against");
  Tree tree(triangles.begin(), triangles.end());
  tree.accelerate_distance_queries();
  Eigen::VectorXd d(P.rows());
  // Queries on a built tree are read-only, so they may run concurrently.
#pragma omp parallel for schedule(static)
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    d(i) = std::sqrt(tree.squared_distance(Kernel::Point_3(P(i, 0), P(i, 1), P(i, 2))));
  return d;
}

}  // namespace shape
