#include "libshape/mesh/closest_point_triangle.h"

#include <algorithm>

namespace shape {

Eigen::Vector3d closest_point_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double t = d1 / (d1 - d3);
    return {1 - t, t, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double t = d2 / (d2 - d6);
    return {1 - t, 0, t};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - t, t};
  }
  const double denom = va + vb + vc;
  if (!(denom > 0)) {
    // Degenerate (collinear corners) past every region test: the nearest of the three edges' points.
    Eigen::Vector3d best(1, 0, 0);
    double best_d2 = (p - a).squaredNorm();
    const Eigen::Vector3d corner[3] = {a, b, c};
    for (int e = 0; e < 3; ++e) {
      const Eigen::Vector3d& s = corner[e];
      const Eigen::Vector3d& t = corner[(e + 1) % 3];
      const double len2 = (t - s).squaredNorm();
      const double u = len2 > 0 ? std::clamp((p - s).dot(t - s) / len2, 0.0, 1.0) : 0.0;
      const double d2e = (s + u * (t - s) - p).squaredNorm();
      if (d2e < best_d2) {
        best_d2 = d2e;
        best.setZero();
        best[e] = 1 - u;
        best[(e + 1) % 3] = u;
      }
    }
    return best;
  }
  const double v = vb / denom, w = vc / denom;
  return {1 - v - w, v, w};
}

}  // namespace shape
