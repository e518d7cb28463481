#include "libshape/deform/surface_attraction.h"

#include <cmath>
#include <string>
#include <utility>

#include <omp.h>

#include "libshape/core/error.h"

namespace shape {

SurfaceAttraction::SurfaceAttraction(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                     const std::vector<bool>& use_face, double epsilon)
    : tree_(V, F, use_face, "surface attraction"), epsilon_(epsilon) {
  if (!(epsilon > 0 && std::isfinite(epsilon))) throw Error("surface attraction: epsilon must be positive");
}

void SurfaceAttraction::set_mirror(Eigen::VectorXi mirror) {
  for (Eigen::Index i = 0; i < mirror.size(); ++i)
    if (mirror(i) < 0 || mirror(i) >= mirror.size() || mirror(mirror(i)) != i)
      throw Error("surface attraction: mirror map entry " + std::to_string(i) +
                  " is out of range or not an involution");
  mirror_ = std::move(mirror);
}

void SurfaceAttraction::set_query_interval(int interval) {
  if (interval < 1)
    throw Error("surface attraction: query interval must be ≥ 1, got " + std::to_string(interval));
  interval_ = interval;
}

double SurfaceAttraction::accumulate(const Eigen::MatrixXd& X, double weight, Eigen::MatrixXd* grad) {
  if (X.cols() != 3) throw Error("surface attraction: vertices must have 3 columns");
  if (grad && (grad->rows() != X.rows() || grad->cols() != 3))
    throw Error("surface attraction: gradient size mismatch");
  const Eigen::Index n = X.rows();
  const bool paired = mirror_.size() > 0;
  if (paired && mirror_.size() != n)
    throw Error("surface attraction: " + std::to_string(n) + " vertices for a mirror map of " +
                std::to_string(mirror_.size()));
  // With a mirror map, vertex i is queried when it is on the plane or the member of its pair this call
  // takes (the smaller index on even calls, the larger on odd ones); its partner copies the mirrored answer.
  const long call = calls_++;
  const bool querying = call % interval_ == 0 || hint_.rows() != n;
  const bool take_larger = (call / interval_) % 2 == 1;
  const auto queried = [&](Eigen::Index i) {
    const Eigen::Index m = mirror_(i);
    return m == i || (m > i) != take_larger;
  };
  if (hint_.rows() != n) {
    hint_.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) hint_.row(i) = tree_.closest_point(X.row(i).transpose()).transpose();
  }
  const double eps2 = epsilon_ * epsilon_;
  Eigen::VectorXd rho(n);
#pragma omp parallel for schedule(static) if (!omp_in_parallel())
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool own = !paired || !querying || queried(i);  // i's term from its own nearest point
    if (!own) continue;
    const Eigen::Vector3d x = X.row(i).transpose();
    const Eigen::Vector3d p = querying ? tree_.closest_point(x, hint_.row(i).transpose())
                                       : Eigen::Vector3d(hint_.row(i).transpose());
    hint_.row(i) = p.transpose();
    const Eigen::Vector3d d = x - p;
    const double r = std::sqrt(d.squaredNorm() + eps2);
    rho(i) = r - epsilon_;
    if (!grad) continue;
    const Eigen::RowVector3d g = (weight / static_cast<double>(n) / r) * d.transpose();
    grad->row(i) += g;
    if (paired && querying && mirror_(i) != i)
      grad->row(mirror_(i)) += Eigen::RowVector3d(-g.x(), g.y(), g.z());
  }
  if (paired && querying)
    for (Eigen::Index i = 0; i < n; ++i)
      if (!queried(i)) rho(i) = rho(mirror_(i));
  return rho.sum() / static_cast<double>(n);
}

}  // namespace shape
