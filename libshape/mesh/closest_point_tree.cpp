#include "libshape/mesh/closest_point_tree.h"

#include <cmath>
#include <string>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>

#include "libshape/core/error.h"

namespace shape {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Triangle = Kernel::Triangle_3;
using Primitive = CGAL::AABB_triangle_primitive<Kernel, std::vector<Triangle>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<Kernel, Primitive>>;

Point to_point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
Eigen::Vector3d to_eigen(const Point& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

struct ClosestPointTree::Impl {
  std::vector<Triangle> triangles;  // the tree holds iterators into this
  Tree tree;
};

ClosestPointTree::ClosestPointTree(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                   const std::vector<bool>& use_face, const char* what)
    : impl_(std::make_unique<Impl>()) {
  const std::string name = what;
  if (V.cols() != 3 || F.cols() != 3) throw Error(name + ": vertices and faces must have 3 columns");
  if (!use_face.empty() && use_face.size() != static_cast<size_t>(F.rows()))
    throw Error(name + ": use_face has " + std::to_string(use_face.size()) + " entries for " +
                std::to_string(F.rows()) + " faces");
  impl_->triangles.reserve(static_cast<size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw Error(name + ": face " + std::to_string(f) + " has an index out of range");
    if (!use_face.empty() && !use_face[f]) continue;
    const auto p = [&](int k) { return to_point(V.row(F(f, k)).transpose()); };
    Triangle t(p(0), p(1), p(2));
    if (t.squared_area() > 0) impl_->triangles.push_back(t);
  }
  if (impl_->triangles.empty()) throw Error(name + ": no face of positive area to measure against");
  impl_->tree.rebuild(impl_->triangles.begin(), impl_->triangles.end());
  impl_->tree.accelerate_distance_queries();
}

ClosestPointTree::~ClosestPointTree() = default;
ClosestPointTree::ClosestPointTree(ClosestPointTree&&) noexcept = default;
ClosestPointTree& ClosestPointTree::operator=(ClosestPointTree&&) noexcept = default;

Eigen::Vector3d ClosestPointTree::closest_point(const Eigen::Vector3d& q) const {
  return to_eigen(impl_->tree.closest_point(to_point(q)));
}

Eigen::Vector3d ClosestPointTree::closest_point(const Eigen::Vector3d& q, const Eigen::Vector3d& hint) const {
  return to_eigen(impl_->tree.closest_point(to_point(q), to_point(hint)));
}

double ClosestPointTree::distance(const Eigen::Vector3d& q) const {
  return std::sqrt(impl_->tree.squared_distance(to_point(q)));
}

int ClosestPointTree::triangles() const { return static_cast<int>(impl_->triangles.size()); }

}  // namespace shape
