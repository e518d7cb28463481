#include "libshape/runtime/scene_terms.h"

#include <cmath>

#include <Eigen/Geometry>

#include "libshape/core/error.h"

namespace shape {

PlaneDistance plane_distance(const Eigen::Matrix<double, 4, 3>& P) {
  if (!P.allFinite()) throw Error("plane distance: non-finite point");
  const Eigen::Vector3d a = P.row(0), b = P.row(1), c = P.row(2), d = P.row(3);
  const Eigen::Vector3d u = b - a, v = c - a, w = d - a;
  const Eigen::Vector3d n = u.cross(v);
  const double nn = n.norm();
  // Collinear relative to the triangle's own size, so the test is independent of units.
  if (!(nn > 1e-12 * (u.squaredNorm() + v.squaredNorm())))
    throw Error("plane distance: the first three points are collinear, no plane passes through them");
  const double s = n.dot(w) / nn;  // signed distance
  PlaneDistance r;
  r.distance = std::abs(s);
  const double sign = s > 0 ? 1.0 : (s < 0 ? -1.0 : 0.0);
  // s = (u × v)·w / |u × v|; ds/dn = (w − s n̂)/|n|, dn/du = −[v]×, dn/dv = [u]×.
  const Eigen::Vector3d gn = (w - s * n / nn) / nn;
  const Eigen::Vector3d gu = v.cross(gn);  // (−[v]×)ᵀ gn
  const Eigen::Vector3d gv = gn.cross(u);  // [u]×ᵀ gn
  const Eigen::Vector3d gw = n / nn;
  r.gradient.row(1) = sign * gu.transpose();
  r.gradient.row(2) = sign * gv.transpose();
  r.gradient.row(3) = sign * gw.transpose();
  r.gradient.row(0) = -(r.gradient.row(1) + r.gradient.row(2) + r.gradient.row(3));
  return r;
}

PlaneDistance wheel_plane_distance(const Eigen::MatrixXd& V, const WheelRegions& regions) {
  return plane_distance(wheel_centroids(V, regions));
}

}  // namespace shape
