#include "libshape/mesh/sagittal_plane.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <omp.h>
#include <Eigen/Geometry>

#include "libshape/core/error.h"
#include "libshape/mesh/closest_point_tree.h"
#include "libshape/mesh/sample_surface.h"

namespace shape {
namespace {

void check(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const SagittalPlaneOptions& o,
           const std::string& what) {
  const std::string name = "'" + what + "': sagittal plane: ";
  if (V.cols() != 3 || F.cols() != 3) throw Error(name + "vertices must be n×3 and faces m×3");
  if (!V.allFinite()) throw Error(name + "a vertex coordinate is not finite");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw Error(name + "a face index is out of range");
  if (o.samples < 1 || !(o.keep > 0 && o.keep <= 1) || !(o.search >= 0 && o.search <= 1) ||
      o.scan_steps < 3 || o.scan_samples < 1 || !(o.tolerance > 0) || !std::isfinite(o.tolerance) ||
      !(o.far_threshold > 0) || !std::isfinite(o.far_threshold))
    throw Error(name +
                "bad options (samples ≥ 1, keep in (0, 1], search in [0, 1], scan_steps ≥ 3, "
                "scan_samples ≥ 1, tolerance and far_threshold > 0)");
}

// The mirror distances of one model's samples, with the nearest point of each sample's last query kept as
// the hint of its next (the plane moves little between queries, and the hint only speeds the search up).
class MirrorDistances {
 public:
  MirrorDistances(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const SagittalPlaneOptions& o,
                  const std::string& what)
      : keep_(o.keep) {
    const std::string name = "'" + what + "': sagittal plane";
    // Faces of positive area only: the box, the samples and the tree see the same surface.
    std::vector<bool> used(static_cast<size_t>(F.rows()), false);
    lo_.setConstant(INFINITY);
    hi_.setConstant(-INFINITY);
    Eigen::MatrixXi G(F.rows(), 3);
    Eigen::Index g = 0;
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
      if (!((b - a).cross(c - a).norm() > 0)) continue;
      G.row(g++) = F.row(f);
      for (const auto& p : {a, b, c}) lo_ = lo_.cwiseMin(p), hi_ = hi_.cwiseMax(p);
    }
    if (g == 0) throw Error(name + ": the mesh has no face of positive area");
    G.conservativeResize(g, 3);
    tree_ = std::make_unique<ClosestPointTree>(V, G, std::vector<bool>{}, name.c_str());
    P_ = sample_surface(V, G, o.samples, o.seed).points;
    hint_ = P_;
    d_.resize(static_cast<size_t>(P_.rows()));
  }
  Eigen::Vector3d lo() const { return lo_; }
  Eigen::Vector3d hi() const { return hi_; }
  // The distances for the plane x = c (or the plane perpendicular to `axis` at c) of the first `count`
  // samples (all when negative), in sample order; on the calling thread only unless `parallel` (a few
  // hundred queries cost less than waking the threads).
  const std::vector<double>& distances(double c, Eigen::Index count = -1, int axis = 0,
                                       bool parallel = true) {
    const Eigen::Index n = count < 0 ? P_.rows() : std::min(count, P_.rows());
    d_.resize(static_cast<size_t>(n));
    const bool nested = omp_in_parallel() != 0;
#pragma omp parallel for schedule(static) if (!nested && parallel)
    for (Eigen::Index i = 0; i < n; ++i) {
      Eigen::Vector3d q = P_.row(i).transpose();
      q[axis] = 2 * c - q[axis];
      const Eigen::Vector3d h = hint_.row(i);
      const Eigen::Vector3d p = tree_->closest_point(q, h);
      hint_.row(i) = p.transpose();
      d_[static_cast<size_t>(i)] = (q - p).norm();
    }
    return d_;
  }
  // The robust mean: the mean of the smallest keep share of the distances.
  double score(double c, Eigen::Index count = -1) { return robust_mean(distances(c, count)); }
  double robust_mean(std::vector<double> d) const {
    const size_t k =
        std::max<size_t>(1, static_cast<size_t>(std::ceil(keep_ * static_cast<double>(d.size()))));
    std::sort(d.begin(), d.end());
    double sum = 0;
    for (size_t i = 0; i < k; ++i) sum += d[i];
    return sum / static_cast<double>(k);
  }

 private:
  double keep_;
  Eigen::Vector3d lo_, hi_;
  std::unique_ptr<ClosestPointTree> tree_;
  Eigen::MatrixXd P_, hint_;
  std::vector<double> d_;
};

// The figures at plane c across `axis` (asymmetry at the box centre filled by the caller).
SagittalPlane measure(MirrorDistances& m, double c, const SagittalPlaneOptions& o, int axis = 0) {
  SagittalPlane p;
  p.offset = c;
  p.box_center = 0.5 * (m.lo()[axis] + m.hi()[axis]);
  p.size = (m.hi() - m.lo()).maxCoeff();
  p.far_threshold = o.far_threshold * p.size;
  const std::vector<double>& d = m.distances(c, -1, axis);
  p.distance = m.robust_mean(d);
  p.asymmetry = p.distance / p.size;
  const auto far = std::count_if(d.begin(), d.end(), [&](double x) { return x > p.far_threshold; });
  p.far_share = static_cast<double>(far) / static_cast<double>(d.size());
  return p;
}

}  // namespace

SagittalPlane sagittal_plane_at(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, double c,
                                const SagittalPlaneOptions& o, const std::string& what) {
  check(V, F, o, what);
  if (!std::isfinite(c)) throw Error("'" + what + "': sagittal plane: the plane's offset is not finite");
  MirrorDistances m(V, F, o, what);
  SagittalPlane p = measure(m, c, o);
  p.box_asymmetry = m.score(p.box_center) / p.size;
  return p;
}

std::array<SagittalPlane, 3> mirror_planes_across(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                  const std::array<bool, 3>& axes,
                                                  const SagittalPlaneOptions& o, const std::string& what) {
  check(V, F, o, what);
  MirrorDistances m(V, F, o, what);
  std::array<SagittalPlane, 3> out{};
  for (int k = 0; k < 3; ++k) {
    if (!axes[k]) continue;
    const double box = 0.5 * (m.lo()[k] + m.hi()[k]), half = o.search * (m.hi()[k] - m.lo()[k]);
    double best_c = box, best_score = INFINITY;
    int best = 0;
    const int n = half > 0 ? o.scan_steps : 1;
    for (int i = 0; i < n; ++i) {
      const double c = n == 1 ? box : box - half + 2 * half * i / (n - 1);
      const double score = m.robust_mean(m.distances(c, o.scan_samples, k, false));
      if (score < best_score) best_score = score, best_c = c, best = i;
    }
    out[k] = measure(m, best_c, o, k);
    out[k].at_search_limit = n > 1 && (best == 0 || best == n - 1);
    out[k].box_asymmetry = m.robust_mean(m.distances(box, -1, k)) / out[k].size;
  }
  return out;
}

SagittalPlane sagittal_plane(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                             const SagittalPlaneOptions& o, const std::string& what) {
  check(V, F, o, what);
  MirrorDistances m(V, F, o, what);
  const double box = 0.5 * (m.lo().x() + m.hi().x()), width = m.hi().x() - m.lo().x();
  const double half = o.search * width;  // 0 for a model flat in x: it is its own mirror image
  double best_c = box;
  bool at_limit = false;
  if (half > 0) {
    const int n = o.scan_steps;
    const auto at = [&](int i) { return box - half + 2 * half * i / (n - 1); };
    int best = 0;
    double best_score = INFINITY;
    for (int i = 0; i < n; ++i) {
      const double s = m.score(at(i), o.scan_samples);
      if (s < best_score) best_score = s, best = i;
    }
    at_limit = best == 0 || best == n - 1;
    // Golden-section search in the bracket of the best scan point's neighbours.
    const double phi = 0.5 * (std::sqrt(5.0) - 1);
    double a = at(std::max(best - 1, 0)), b = at(std::min(best + 1, n - 1));
    double x1 = b - phi * (b - a), x2 = a + phi * (b - a);
    best_c = at(best);
    best_score = m.score(best_c);  // on all samples, as the refined points are
    double f1 = m.score(x1), f2 = m.score(x2);
    while (b - a > o.tolerance * width) {
      if (f1 < f2) {
        b = x2, x2 = x1, f2 = f1;
        x1 = b - phi * (b - a), f1 = m.score(x1);
      } else {
        a = x1, x1 = x2, f1 = f2;
        x2 = a + phi * (b - a), f2 = m.score(x2);
      }
    }
    // The refined point only where it beats the scan's best (a bracket end can be the optimum).
    const double refined = f1 < f2 ? x1 : x2;
    if (std::min(f1, f2) < best_score) best_c = refined;
  }
  SagittalPlane p = measure(m, best_c, o);
  p.at_search_limit = at_limit;
  p.box_asymmetry = m.score(box) / p.size;
  return p;
}

std::string asymmetry_warning(const SagittalPlane& p) {
  if (!(p.far_share > kNotableFarShare) && !(std::abs(p.offset - p.box_center) > kNotableOffset * p.size))
    return "";
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "asymmetric CAD: mirror plane x = %.4g m, %.3g m from the box centre; %.1f %% of the surface "
                "has no mirror image within %.3g m; robust mirror distance %.3g m",
                p.offset, p.offset - p.box_center, 100 * p.far_share, p.far_threshold, p.distance);
  return buf;
}

}  // namespace shape
