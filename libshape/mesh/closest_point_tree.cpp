#include "libshape/mesh/closest_point_tree.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include <Eigen/Geometry>

#include "libshape/core/error.h"
#include "libshape/mesh/closest_point_triangle.h"

namespace shape {
namespace {

using Vec = Eigen::Vector3d;

constexpr int kLeafSize = 4;
constexpr int kMaxDepth = 64;  // the median split halves every node: 2^64 triangles are never indexed

struct Triangle {
  Vec a, b, c;
};

// The nearest point of triangle t to p (mesh/closest_point_triangle.h's barycentric coordinates).
Vec closest_on_triangle(const Vec& p, const Triangle& t) {
  const Vec w = closest_point_triangle(p, t.a, t.b, t.c);
  return t.a + w[1] * (t.b - t.a) + w[2] * (t.c - t.a);
}

// A node of the bounding-volume hierarchy, in depth-first order: an inner node's first child follows it,
// its second is at `second`; a leaf holds triangles [first, first + count).
struct Node {
  Vec lo, hi;
  int first = 0, count = 0, second = 0;
};

double box_squared_distance(const Node& n, const Vec& q) {
  return (n.lo - q).cwiseMax(0.0).cwiseMax(q - n.hi).squaredNorm();
}

}  // namespace

struct ClosestPointTree::Impl {
  std::vector<Triangle> triangles;  // in leaf order
  std::vector<Node> nodes;

  // Builds the subtree over triangles [first, last) of `order` (their centroids `centre`), split at the
  // median of its centroids' widest axis; returns its node's index.
  int build(std::vector<int>& order, const std::vector<Vec>& centre, const std::vector<Triangle>& input,
            int first, int last) {
    const int index = static_cast<int>(nodes.size());
    nodes.emplace_back();
    Vec lo = Vec::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    Vec clo = lo, chi = hi;
    for (int i = first; i < last; ++i) {
      const Triangle& t = input[order[i]];
      lo = lo.cwiseMin(t.a).cwiseMin(t.b).cwiseMin(t.c);
      hi = hi.cwiseMax(t.a).cwiseMax(t.b).cwiseMax(t.c);
      clo = clo.cwiseMin(centre[order[i]]);
      chi = chi.cwiseMax(centre[order[i]]);
    }
    nodes[index].lo = lo;
    nodes[index].hi = hi;
    if (last - first <= kLeafSize) {
      nodes[index].first = static_cast<int>(triangles.size());
      nodes[index].count = last - first;
      for (int i = first; i < last; ++i) triangles.push_back(input[order[i]]);
      return index;
    }
    int axis;
    (chi - clo).maxCoeff(&axis);
    const int mid = first + (last - first) / 2;
    // Ties broken by index, so which triangles go to each child does not depend on the standard
    // library's nth_element.
    std::nth_element(order.begin() + first, order.begin() + mid, order.begin() + last, [&](int x, int y) {
      return centre[x][axis] < centre[y][axis] || (centre[x][axis] == centre[y][axis] && x < y);
    });
    build(order, centre, input, first, mid);
    const int second = build(order, centre, input, mid, last);  // grows `nodes`: index it after
    nodes[index].second = second;
    return index;
  }

  // The nearest point to q among those closer than sqrt(bound2); false when there is none.
  bool nearest(const Vec& q, double bound2, Vec& best) const {
    struct Entry {
      int node;
      double d2;
    };
    Entry stack[2 * kMaxDepth];
    int top = 0;
    double best2 = bound2;
    bool found = false;
    const double d_root = box_squared_distance(nodes[0], q);
    if (d_root < best2) stack[top++] = {0, d_root};
    while (top > 0) {
      const Entry e = stack[--top];
      if (e.d2 >= best2) continue;  // the bound shrank since it was pushed
      const Node& n = nodes[e.node];
      if (n.count > 0) {
        for (int i = n.first; i < n.first + n.count; ++i) {
          const Vec p = closest_on_triangle(q, triangles[i]);
          const double d2 = (p - q).squaredNorm();
          if (d2 < best2) best2 = d2, best = p, found = true;
        }
        continue;
      }
      // The nearer child is searched first: its answer shrinks the bound the farther one must beat.
      const int a = e.node + 1, b = n.second;
      const double da = box_squared_distance(nodes[a], q), db = box_squared_distance(nodes[b], q);
      const Entry near_child = da <= db ? Entry{a, da} : Entry{b, db};
      const Entry far_child = da <= db ? Entry{b, db} : Entry{a, da};
      if (far_child.d2 < best2) stack[top++] = far_child;
      if (near_child.d2 < best2) stack[top++] = near_child;
    }
    return found;
  }

  Vec closest(const Vec& q, double bound2) const {
    Vec best = Vec::Constant(std::numeric_limits<double>::quiet_NaN());
    // A hint off the surface may be nearer than every triangle: then the bound it gave found nothing,
    // and the search runs again without one.
    if (!nearest(q, bound2, best)) nearest(q, std::numeric_limits<double>::infinity(), best);
    return best;
  }
};

ClosestPointTree::ClosestPointTree(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                   const std::vector<bool>& use_face, const char* what)
    : impl_(std::make_unique<Impl>()) {
  const std::string name = what;
  if (V.cols() != 3 || F.cols() != 3) throw Error(name + ": vertices and faces must have 3 columns");
  if (!use_face.empty() && use_face.size() != static_cast<size_t>(F.rows()))
    throw Error(name + ": use_face has " + std::to_string(use_face.size()) + " entries for " +
                std::to_string(F.rows()) + " faces");
  std::vector<Triangle> input;
  input.reserve(static_cast<size_t>(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= V.rows())
        throw Error(name + ": face " + std::to_string(f) + " has an index out of range");
    if (!use_face.empty() && !use_face[f]) continue;
    const Triangle t{V.row(F(f, 0)).transpose(), V.row(F(f, 1)).transpose(), V.row(F(f, 2)).transpose()};
    if ((t.b - t.a).cross(t.c - t.a).squaredNorm() > 0) input.push_back(t);
  }
  if (input.empty()) throw Error(name + ": no face of positive area to measure against");
  std::vector<Vec> centre(input.size());
  for (size_t i = 0; i < input.size(); ++i) centre[i] = (input[i].a + input[i].b + input[i].c) / 3.0;
  std::vector<int> order(input.size());
  std::iota(order.begin(), order.end(), 0);
  impl_->triangles.reserve(input.size());
  impl_->nodes.reserve(2 * input.size() / kLeafSize + 1);
  impl_->build(order, centre, input, 0, static_cast<int>(input.size()));
}

ClosestPointTree::~ClosestPointTree() = default;
ClosestPointTree::ClosestPointTree(ClosestPointTree&&) noexcept = default;
ClosestPointTree& ClosestPointTree::operator=(ClosestPointTree&&) noexcept = default;

Eigen::Vector3d ClosestPointTree::closest_point(const Eigen::Vector3d& q) const {
  return impl_->closest(q, std::numeric_limits<double>::infinity());
}

Eigen::Vector3d ClosestPointTree::closest_point(const Eigen::Vector3d& q, const Eigen::Vector3d& hint) const {
  // Just above the hint's squared distance, so that a hint on the surface is itself found again.
  const double d2 = (hint - q).squaredNorm();
  return impl_->closest(q, std::isfinite(d2) ? d2 * (1 + 1e-12) + std::numeric_limits<double>::min()
                                             : std::numeric_limits<double>::infinity());
}

double ClosestPointTree::distance(const Eigen::Vector3d& q) const { return (closest_point(q) - q).norm(); }

int ClosestPointTree::triangles() const { return static_cast<int>(impl_->triangles.size()); }

}  // namespace shape
