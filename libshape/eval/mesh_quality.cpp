#include "libshape/eval/mesh_quality.h"

#include <algorithm>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include "libshape/core/error.h"

namespace shape {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;

void check_faces(const Eigen::MatrixXi& F, Eigen::Index n, const char* what) {
  if (F.cols() != 3)
    throw Error(std::string(what) + ": faces must be m×3, got " + std::to_string(F.cols()) + " columns");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= n)
        throw Error(std::string(what) + ": face " + std::to_string(f) + " has index " +
                    std::to_string(F(f, k)) + " out of range [0, " + std::to_string(n) + ")");
}

Eigen::Vector3d face_normal(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
  return (b - a).cross(c - a);
}

}  // namespace

std::vector<int> flipped_faces(const Eigen::MatrixXd& V_template, const Eigen::MatrixXd& V,
                               const Eigen::MatrixXi& F) {
  if (V_template.cols() != 3 || V.cols() != 3 || V_template.rows() != V.rows())
    throw Error("count_flipped_faces: template and deformed vertices must both be n×3 with the same n, got " +
                std::to_string(V_template.rows()) + "×" + std::to_string(V_template.cols()) + " and " +
                std::to_string(V.rows()) + "×" + std::to_string(V.cols()));
  check_faces(F, V.rows(), "count_flipped_faces");
  std::vector<int> flipped;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    if (face_normal(V_template, F, f).dot(face_normal(V, F, f)) < 0) flipped.push_back(static_cast<int>(f));
  return flipped;
}

int count_flipped_faces(const Eigen::MatrixXd& V_template, const Eigen::MatrixXd& V,
                        const Eigen::MatrixXi& F) {
  return static_cast<int>(flipped_faces(V_template, V, F).size());
}

std::vector<std::array<int, 2>> self_intersecting_pairs(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  if (V.cols() != 3) throw Error("count_self_intersections: vertices must be n×3");
  if (!V.allFinite()) throw Error("count_self_intersections: vertices contain NaN or infinite coordinates");
  check_faces(F, V.rows(), "count_self_intersections");
  SurfaceMesh mesh;
  std::vector<SurfaceMesh::Vertex_index> vid(static_cast<size_t>(V.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    vid[i] = mesh.add_vertex(Kernel::Point_3(V(i, 0), V(i, 1), V(i, 2)));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    if (F(f, 0) == F(f, 1) || F(f, 1) == F(f, 2) || F(f, 0) == F(f, 2))
      throw Error("count_self_intersections: face " + std::to_string(f) + " repeats a vertex");
    if (mesh.add_face(vid[F(f, 0)], vid[F(f, 1)], vid[F(f, 2)]) == SurfaceMesh::null_face())
      throw Error("count_self_intersections: face " + std::to_string(f) +
                  " makes the mesh non-manifold or inconsistently oriented");
  }
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  CGAL::Polygon_mesh_processing::self_intersections(mesh, std::back_inserter(pairs));
  std::vector<std::array<int, 2>> out;
  for (const auto& [a, b] : pairs)
    if (a != b)  // (f, f) marks a degenerate face, not an intersection
      out.push_back({static_cast<int>(std::min(a.idx(), b.idx())), static_cast<int>(std::max(a.idx(), b.idx()))});
  std::sort(out.begin(), out.end());
  return out;
}

int count_self_intersections(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  return static_cast<int>(self_intersecting_pairs(V, F).size());
}

}  // namespace shape
