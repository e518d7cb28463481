#include "libshape/deform/orientation_barrier.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "libshape/core/error.h"

namespace shape {

OrientationBarrier::OrientationBarrier(const Eigen::MatrixXd& templV, const Eigen::MatrixXi& F, double margin,
                                       double epsilon)
    : F_(F), reference_(F.rows(), 3), margin_(margin), epsilon_(epsilon) {
  if (templV.cols() != 3 || F.cols() != 3)
    throw Error("orientation barrier: the template must be n×3 vertices and m×3 faces");
  if (!(margin >= 0 && margin < 1) || !(epsilon > 0) || !std::isfinite(epsilon))
    throw Error("orientation barrier: margin must be in [0, 1) and epsilon finite and > 0");
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= templV.rows())
        throw Error("orientation barrier: face " + std::to_string(f) + " has an index out of range");
    const Eigen::Vector3d a = templV.row(F(f, 0)), b = templV.row(F(f, 1)), c = templV.row(F(f, 2));
    const Eigen::Vector3d t = (b - a).cross(c - a);
    if (!(t.norm() > 0))
      throw Error("orientation barrier: template face " + std::to_string(f) + " is degenerate");
    reference_.row(f) = t.normalized().transpose();
  }
}

double OrientationBarrier::accumulate(const Eigen::MatrixXd& V, double weight, Eigen::MatrixXd* grad) const {
  double loss = 0;
  for (Eigen::Index f = 0; f < F_.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F_(f, 0)), b = V.row(F_(f, 1)), c = V.row(F_(f, 2));
    const Eigen::Vector3d e1 = b - a, e2 = c - a;
    const Eigen::Vector3d n = e1.cross(e2);
    const Eigen::Vector3d t = reference_.row(f).transpose();
    const double len = n.norm(), d = len + epsilon_;
    const double cos = n.dot(t) / d;
    const double gap = margin_ - cos;
    if (!(gap > 0)) continue;
    loss += gap * gap;
    if (!grad) continue;
    // dc/dn = t/d − (n·t) n / (d² |n|); with g = weight · dP/dn, n = e1 × e2 gives
    // dP/db = e2 × g, dP/dc = g × e1, dP/da = −(dP/db + dP/dc).
    Eigen::Vector3d dc_dn = t / d;
    if (len > 0) dc_dn -= (n.dot(t) / (d * d * len)) * n;
    const Eigen::Vector3d g = (-2.0 * weight * gap) * dc_dn;
    const Eigen::Vector3d gb = e2.cross(g), gc = g.cross(e1);
    grad->row(F_(f, 1)) += gb.transpose();
    grad->row(F_(f, 2)) += gc.transpose();
    grad->row(F_(f, 0)) -= (gb + gc).transpose();
  }
  return loss;
}

}  // namespace shape
