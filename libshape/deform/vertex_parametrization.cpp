#include "libshape/deform/vertex_parametrization.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "libshape/core/error.h"

namespace shape {

VertexParametrization::VertexParametrization(const Eigen::MatrixX3d& V0, const Eigen::VectorXi& mirror)
    : V0_(V0) {
  if (V0.rows() == 0) throw Error("vertex parametrization: the initial shape has no vertex");
  if (!V0.allFinite()) throw Error("vertex parametrization: the initial shape has a non-finite coordinate");
  const Eigen::Index n = V0.rows();
  unknowns_ = n;
  if (mirror.size() > 0) {
    if (mirror.size() != n)
      throw Error("vertex parametrization: the mirror map has " + std::to_string(mirror.size()) +
                  " entries for " + std::to_string(n) + " vertices");
    for (Eigen::Index i = 0; i < n; ++i)
      if (mirror(i) < 0 || mirror(i) >= n || mirror(mirror(i)) != i)
        throw Error("vertex parametrization: the mirror map is not an involution on [0, n) (vertex " +
                    std::to_string(i) + ")");
    row_.resize(n);
    on_plane_.assign(n, false);
    unknowns_ = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index j = mirror(i);
      if (j < i) {
        row_(i) = row_(j);
        continue;
      }
      row_(i) = static_cast<int>(unknowns_++);
      if (j == i) {
        on_plane_[i] = true;
        V0_(i, 0) = 0;
        continue;
      }
      Eigen::RowVector3d p = 0.5 * (V0.row(i) + V0.row(j));
      p.x() = 0.5 * (V0(i, 0) - V0(j, 0));
      V0_.row(i) = p;
      V0_.row(j) = Eigen::RowVector3d(-p.x(), p.y(), p.z());
    }
  }
  base_.resize(n, 3);
  sign_.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      // torch.sign would pin a coordinate at exactly 0; it takes the + side here.
      const double a = std::clamp(std::abs(V0_(i, k)), 1e-6, 1 - 1e-6);
      base_(i, k) = std::log(a / (1 - a));
      sign_(i, k) = V0_(i, k) < 0 ? -1.0 : 1.0;
    }
  // A pair at x = 0 on both sides (not on the plane by the map) still mirrors: opposite signs.
  if (symmetric())
    for (Eigen::Index i = 0; i < n; ++i)
      if (mirror(i) > i) sign_(mirror(i), 0) = -sign_(i, 0);
}

void VertexParametrization::forward(const Eigen::MatrixXd& displace, const Eigen::MatrixXd& centre,
                                    Eigen::MatrixXd& V) {
  const Eigen::Index n = base_.rows();
  if (displace.rows() != unknowns_ || displace.cols() != 3 || centre.rows() != 1 || centre.cols() != 3)
    throw Error("vertex parametrization: displace must be " + std::to_string(unknowns_) +
                "×3 and centre 1×3");
  V.resize(n, 3);
  dv_dd_.resize(n, 3);
  dv_dc_.resize(n, 3);
  const bool sym = symmetric();
  for (int k = 0; k < 3; ++k) {
    const double c = sym && k == 0 ? 0.0 : std::tanh(centre(0, k)), dc = sym && k == 0 ? 0.0 : 1 - c * c;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (sym && k == 0 && on_plane_[i]) {
        V(i, k) = dv_dd_(i, k) = dv_dc_(i, k) = 0;
        continue;
      }
      const double d = sym ? displace(row_(i), k) : displace(i, k);
      const double s = 1.0 / (1.0 + std::exp(-(base_(i, k) + d)));
      const double w = sign_(i, k) * s, dw = sign_(i, k) * s * (1 - s);
      const bool pos = w >= 0;
      V(i, k) = (pos ? w * (1 - c) : w * (1 + c)) + c;
      dv_dd_(i, k) = (pos ? 1 - c : 1 + c) * dw;
      dv_dc_(i, k) = (pos ? 1 - w : 1 + w) * dc;
    }
  }
}

void VertexParametrization::backward(const Eigen::MatrixXd& dE_dV, Eigen::MatrixXd& dE_ddisplace,
                                     Eigen::MatrixXd& dE_dcentre) const {
  if (dv_dd_.rows() != base_.rows()) throw Error("vertex parametrization: backward() before forward()");
  if (dE_dV.rows() != base_.rows() || dE_dV.cols() != 3)
    throw Error("vertex parametrization: dE/dV must be n×3");
  dE_dcentre = dE_dV.cwiseProduct(dv_dc_).colwise().sum();
  if (!symmetric()) {
    dE_ddisplace = dE_dV.cwiseProduct(dv_dd_);
    return;
  }
  dE_ddisplace = Eigen::MatrixXd::Zero(unknowns_, 3);
  for (Eigen::Index i = 0; i < base_.rows(); ++i)
    dE_ddisplace.row(row_(i)) += dE_dV.row(i).cwiseProduct(dv_dd_.row(i));
}

}  // namespace shape
