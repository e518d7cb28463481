#include "libshape/deform/surface_attraction.h"

#include <cmath>

#include <omp.h>

#include "libshape/core/error.h"

namespace shape {

SurfaceAttraction::SurfaceAttraction(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                     const std::vector<bool>& use_face, double epsilon)
    : tree_(V, F, use_face, "surface attraction"), epsilon_(epsilon) {
  if (!(epsilon > 0 && std::isfinite(epsilon))) throw Error("surface attraction: epsilon must be positive");
}

double SurfaceAttraction::accumulate(const Eigen::MatrixXd& X, double weight, Eigen::MatrixXd* grad) {
  if (X.cols() != 3) throw Error("surface attraction: vertices must have 3 columns");
  if (grad && (grad->rows() != X.rows() || grad->cols() != 3))
    throw Error("surface attraction: gradient size mismatch");
  const Eigen::Index n = X.rows();
  if (hint_.rows() != n) {
    hint_.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) hint_.row(i) = tree_.closest_point(X.row(i).transpose()).transpose();
  }
  const double eps2 = epsilon_ * epsilon_;
  Eigen::VectorXd rho(n);
#pragma omp parallel for schedule(static) if (!omp_in_parallel())
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d x = X.row(i).transpose();
    const Eigen::Vector3d p = tree_.closest_point(x, hint_.row(i).transpose());
    hint_.row(i) = p.transpose();
    const Eigen::Vector3d d = x - p;
    const double r = std::sqrt(d.squaredNorm() + eps2);
    rho(i) = r - epsilon_;
    if (grad) grad->row(i) += (weight / static_cast<double>(n) / r) * d.transpose();
  }
  return rho.sum() / static_cast<double>(n);
}

}  // namespace shape
