#include "libshape/deform/surface_completeness.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <flann/flann.hpp>

#include "libshape/core/error.h"
#include "libshape/mesh/closest_point_triangle.h"

namespace shape {

SurfaceCompleteness::SurfaceCompleteness(const Eigen::MatrixXd& samples, const Eigen::MatrixXi& F, int n,
                                         double epsilon)
    : samples_(samples), F_(F), n_(n), epsilon_(epsilon) {
  if (samples.rows() == 0 || samples.cols() != 3 || !samples.allFinite())
    throw Error("surface completeness: the samples must be a non-empty, finite s×3 matrix");
  if (F.rows() == 0 || F.cols() != 3)
    throw Error("surface completeness: the faces must be a non-empty m×3 matrix");
  if (n < 1) throw Error("surface completeness: the mesh has no vertex");
  if (F.minCoeff() < 0 || F.maxCoeff() >= n)
    throw Error("surface completeness: a face index is outside [0, " + std::to_string(n) + ")");
  if (!(epsilon > 0 && std::isfinite(epsilon))) throw Error("surface completeness: epsilon must be positive");
  ring_start_.assign(static_cast<size_t>(n) + 1, 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++ring_start_[F(f, k) + 1];
  for (int i = 0; i < n; ++i) {
    if (ring_start_[i + 1] == 0)
      throw Error("surface completeness: vertex " + std::to_string(i) + " is on no face");
    ring_start_[i + 1] += ring_start_[i];
  }
  ring_.resize(ring_start_[n]);
  std::vector<int> fill(ring_start_.begin(), ring_start_.end() - 1);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ring_[fill[F(f, k)]++] = static_cast<int>(f);
}

void SurfaceCompleteness::set_mirror(bool on) { mirror_ = on; }

void SurfaceCompleteness::set_query_interval(int interval) {
  if (interval < 1)
    throw Error("surface completeness: query interval must be ≥ 1, got " + std::to_string(interval));
  interval_ = interval;
}

void SurfaceCompleteness::set_inside_weight(double w) {
  if (!(w >= 0 && std::isfinite(w)))
    throw Error("surface completeness: the inside weight must be finite and ≥ 0, got " + std::to_string(w));
  inside_weight_ = w;
}

void SurfaceCompleteness::query(const Eigen::MatrixXd& X, int side) {
  if (!X.allFinite()) throw Error("surface completeness: a vertex coordinate is not finite");
  const Eigen::Index s = samples_.rows();
  std::vector<int> active;
  for (Eigen::Index j = 0; j < s; ++j)
    if (side < 0 || (samples_(j, 0) >= 0) == (side == 0)) active.push_back(static_cast<int>(j));
  face_.setConstant(s, -1);
  bary_.setZero(s, 3);
  sample_weight_.setOnes(s);
  active_ = static_cast<int>(active.size());
  if (active.empty()) return;
  // FLANN wants row-major contiguous rows.
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  RowMajor data = X, queries(active.size(), 3);
  for (size_t a = 0; a < active.size(); ++a) queries.row(a) = samples_.row(active[a]);
  flann::Matrix<double> data_m(data.data(), data.rows(), 3), query_m(queries.data(), queries.rows(), 3);
  flann::Index<flann::L2_Simple<double>> tree(data_m, flann::KDTreeSingleIndexParams(10));
  tree.buildIndex();
  std::vector<size_t> idx(active.size());
  std::vector<double> d2(active.size());
  flann::Matrix<size_t> idx_m(idx.data(), idx.size(), 1);
  flann::Matrix<double> d2_m(d2.data(), d2.size(), 1);
  tree.knnSearch(query_m, idx_m, d2_m, 1, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED));
  for (size_t a = 0; a < active.size(); ++a) {
    const Eigen::Vector3d p = samples_.row(active[a]).transpose();
    const int v = static_cast<int>(idx[a]);
    double best = INFINITY;
    for (int r = ring_start_[v]; r < ring_start_[v + 1]; ++r) {
      const int f = ring_[r];
      const Eigen::Vector3d x0 = X.row(F_(f, 0)), x1 = X.row(F_(f, 1)), x2 = X.row(F_(f, 2));
      const Eigen::Vector3d b = closest_point_triangle(p, x0, x1, x2);
      const double d = (b[0] * x0 + b[1] * x1 + b[2] * x2 - p).squaredNorm();
      if (d < best) best = d, face_(active[a]) = f, bary_.row(active[a]) = b.transpose();
    }
    if (inside_weight_ != 1) {
      const int f = face_(active[a]);
      const Eigen::Vector3d x0 = X.row(F_(f, 0)), x1 = X.row(F_(f, 1)), x2 = X.row(F_(f, 2));
      const Eigen::Vector3d q =
          bary_(active[a], 0) * x0 + bary_(active[a], 1) * x1 + bary_(active[a], 2) * x2;
      if ((x1 - x0).cross(x2 - x0).dot(p - q) < 0) sample_weight_(active[a]) = inside_weight_;
    }
  }
}

double SurfaceCompleteness::accumulate(const Eigen::MatrixXd& X, double weight, Eigen::MatrixXd* grad) {
  if (X.rows() != n_ || X.cols() != 3)
    throw Error("surface completeness: " + std::to_string(X.rows()) + "×" + std::to_string(X.cols()) +
                " vertices for a mesh of " + std::to_string(n_));
  if (grad && (grad->rows() != n_ || grad->cols() != 3))
    throw Error("surface completeness: gradient size mismatch");
  const long call = calls_++;
  if (call % interval_ == 0 || face_.size() == 0)
    query(X, mirror_ ? static_cast<int>((call / interval_) % 2) : -1);
  if (active_ == 0) return 0;
  const double eps2 = epsilon_ * epsilon_;
  const double scale = weight / static_cast<double>(active_);
  double sum = 0;
  for (Eigen::Index j = 0; j < samples_.rows(); ++j) {
    const int f = face_(j);
    if (f < 0) continue;
    const Eigen::RowVector3d q =
        bary_(j, 0) * X.row(F_(f, 0)) + bary_(j, 1) * X.row(F_(f, 1)) + bary_(j, 2) * X.row(F_(f, 2));
    const Eigen::RowVector3d d = q - samples_.row(j);
    const double r = std::sqrt(d.squaredNorm() + eps2);
    sum += sample_weight_(j) * (r - epsilon_);
    if (!grad) continue;
    const Eigen::RowVector3d g = (sample_weight_(j) * scale / r) * d;
    for (int k = 0; k < 3; ++k) grad->row(F_(f, k)) += bary_(j, k) * g;
  }
  return sum / static_cast<double>(active_);
}

}  // namespace shape
