#pragma once
// SoftRas's vertex parametrization of a deforming template (its Model in examples/demo_deform.py), with
// the chain rule back to its unknowns. Per coordinate k of vertex i:
//   w = sign(v₀)·sigmoid(logit|v₀| + displace),  c = tanh(centre_k),
//   v = w ≥ 0 ? w(1 − c) + c : w(1 + c) + c,
// so every vertex stays inside the open box (−1, 1)³ whatever the unknowns (displace n×3, centre 3), and
// displace = 0, centre = 0 gives back v₀. The unknowns are what the optimizer moves; the Jacobian is
// diagonal per coordinate plus one shared column per axis for the centre.
//
// Mirror-symmetric mode (a vertex mirror map given): the shape is kept exactly symmetric about the plane
// x = 0. v₀ is symmetrized, a vertex i and its image m(i) share one row of displace (the row of the smaller
// index; rows in increasing order of that index), the centre's x stays 0 (c_x = 0 whatever centre(0, 0)
// holds, and its gradient is 0), and a vertex on the plane (m(i) = i) keeps x = 0 (no x unknown, gradient
// 0). Since sign(v₀) flips across the plane and |v₀| and the shared displace are equal, v_m(i) is
// (−x_i, y_i, z_i) bit for bit. backward() is the chain rule through the tying: the gradients of the two
// vertices of a pair summed (the mirror image's x through its flipped sign), which is the symmetrized
// gradient of the mesh.
#include <vector>

#include <Eigen/Core>

namespace shape {

class VertexParametrization {
 public:
  // V0: the initial shape, n×3 (n ≥ 1), finite. |v₀| is clamped to [1e-6, 1 − 1e-6] before the logit (the
  // parametrization cannot reach the box's faces or the planes through the origin exactly), and a
  // coordinate at exactly 0 takes the + side. Throws shape::Error when V0 is empty or not finite.
  // mirror: empty (independent vertices) or a vertex mirror map of n entries (template/mirror_map.h, the
  // plane moved to x = 0 as V0 is); V0 is then symmetrized: (V0_i + mirror(V0_m(i)))/2 for the smaller
  // index i of each pair, its image exactly mirrored, x = 0 on the plane. Throws shape::Error when V0 is
  // empty or not finite, or mirror has the wrong size, an entry out of range or is not an involution.
  explicit VertexParametrization(const Eigen::MatrixX3d& V0, const Eigen::VectorXi& mirror = {});

  Eigen::Index vertices() const { return base_.rows(); }
  // Rows of displace: n, or the number of mirror classes (pairs + vertices on the plane) when symmetric.
  Eigen::Index unknowns() const { return unknowns_; }
  bool symmetric() const { return row_.size() > 0; }
  // The initial shape as used (symmetrized when symmetric), n×3.
  const Eigen::MatrixXd& initial() const { return V0_; }

  // V (n×3, overwritten) for the unknowns displace (unknowns()×3) and centre (1×3); remembers the Jacobian
  // at this point for backward(). Throws shape::Error when displace is not unknowns()×3 or centre not 1×3.
  void forward(const Eigen::MatrixXd& displace, const Eigen::MatrixXd& centre, Eigen::MatrixXd& V);

  // Chain rule at the last forward() point: from dE/dV (n×3) to dE/ddisplace (unknowns()×3) and dE/dcentre
  // (1×3), both overwritten. Throws shape::Error before any forward() or when dE_dV is not n×3.
  void backward(const Eigen::MatrixXd& dE_dV, Eigen::MatrixXd& dE_ddisplace,
                Eigen::MatrixXd& dE_dcentre) const;

 private:
  Eigen::MatrixXd V0_;
  Eigen::MatrixXd base_, sign_;    // logit|v₀| and sign(v₀), n×3
  Eigen::MatrixXd dv_dd_, dv_dc_;  // ∂v/∂displace and ∂v/∂centre per coordinate, n×3
  Eigen::VectorXi row_;            // symmetric: vertex i's row of displace; empty otherwise
  std::vector<bool> on_plane_;     // symmetric: m(i) == i
  Eigen::Index unknowns_ = 0;
};

}  // namespace shape
