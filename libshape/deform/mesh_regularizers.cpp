#include "libshape/deform/mesh_regularizers.h"

#include <cmath>
#include <map>
#include <string>
#include <utility>

#include "libshape/core/error.h"

namespace shape {

MeshRegularizers::MeshRegularizers(int n, const Eigen::MatrixXi& F) {
  // Each undirected edge → the opposite corners of the faces using it.
  std::map<std::pair<int, int>, std::vector<int>> opposite;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3), c = F(f, (k + 2) % 3);
      opposite[{std::min(a, b), std::max(a, b)}].push_back(c);
    }
  std::vector<Eigen::Triplet<double>> trip;
  std::vector<int> degree(static_cast<size_t>(n), 0);
  for (const auto& [e, opp] : opposite) {
    if (opp.size() != 2)
      throw Error("mesh regularizers: edge (" + std::to_string(e.first) + ", " + std::to_string(e.second) +
                  ") is used by " + std::to_string(opp.size()) + " faces, expected 2");
    edges_.emplace_back(e.first, e.second, opp[0], opp[1]);
    ++degree[static_cast<size_t>(e.first)];
    ++degree[static_cast<size_t>(e.second)];
  }
  for (const auto& e : edges_) {
    trip.emplace_back(e[0], e[1], -1.0 / degree[static_cast<size_t>(e[0])]);
    trip.emplace_back(e[1], e[0], -1.0 / degree[static_cast<size_t>(e[1])]);
  }
  for (int i = 0; i < n; ++i)
    if (degree[static_cast<size_t>(i)] > 0) trip.emplace_back(i, i, 1.0);
  L_.resize(n, n);
  L_.setFromTriplets(trip.begin(), trip.end());
}

double MeshRegularizers::accumulate_laplacian(const Eigen::MatrixXd& V, double weight, Eigen::MatrixXd* grad) const {
  const Eigen::MatrixXd LV = L_ * V;
  if (grad) *grad += (2.0 * weight) * (L_.transpose() * LV);
  return LV.squaredNorm();
}

double MeshRegularizers::accumulate_flatten(const Eigen::MatrixXd& V, double weight, Eigen::MatrixXd* grad) const {
  double loss = 0;
  for (const auto& e : edges_) {
    const Eigen::Vector3d v0 = V.row(e[0]).transpose();
    const Eigen::Vector3d a = V.row(e[1]).transpose() - v0;
    const Eigen::Vector3d b1 = V.row(e[2]).transpose() - v0, b2 = V.row(e[3]).transpose() - v0;
    const double n = a.squaredNorm();
    if (!(n > 0)) continue;
    // u_k: b_k's component orthogonal to the shared edge; cos θ = u1·u2 / (|u1| |u2|).
    const double s1 = a.dot(b1) / n, s2 = a.dot(b2) / n;
    const Eigen::Vector3d u1 = b1 - s1 * a, u2 = b2 - s2 * a;
    const double m1 = u1.norm(), m2 = u2.norm();
    if (!(m1 > 0 && m2 > 0)) continue;
    const double cos = u1.dot(u2) / (m1 * m2);
    loss += (cos + 1) * (cos + 1);
    if (!grad) continue;
    // With the edge held fixed, d(u1·u2)/db1 = u2 and d|u1|/db1 = u1/|u1|; with b held fixed,
    // d(u1·u2)/da = −s2 u1 − s1 u2 and d|u_k|/da = −s_k u_k/|u_k|.
    const double g = weight * 2 * (cos + 1), inv = 1.0 / (m1 * m2);
    const Eigen::Vector3d gb1 = g * (u2 * inv - cos * u1 / (m1 * m1));
    const Eigen::Vector3d gb2 = g * (u1 * inv - cos * u2 / (m2 * m2));
    const Eigen::Vector3d ga =
        g * (-(s2 * u1 + s1 * u2) * inv + cos * (s1 * u1 / (m1 * m1) + s2 * u2 / (m2 * m2)));
    grad->row(e[1]) += ga.transpose();
    grad->row(e[2]) += gb1.transpose();
    grad->row(e[3]) += gb2.transpose();
    grad->row(e[0]) -= (ga + gb1 + gb2).transpose();
  }
  return loss;
}

}  // namespace shape
