#include "libshape/deform/deform_objective.h"

#include <cmath>
#include <iterator>
#include <string>
#include <utility>

#include <omp.h>

#include "libshape/core/error.h"
#include "libshape/render/neg_iou_loss.h"
#include "libshape/render/rasterize_faces.h"

namespace shape {

std::vector<double> hard_silhouette(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                                    int res) {
  std::vector<double> m;
  rasterize_coverage(project_to_pixels(V, camera, res, res), F, res, res, 1e-6, m);
  return m;
}

std::vector<double> flip_left_right(const std::vector<double>& image, int res) {
  if (res < 1 || image.size() != static_cast<size_t>(res) * res)
    throw Error("flip_left_right: the image is not " + std::to_string(res) + "² pixels");
  std::vector<double> out;
  out.reserve(image.size());  // filled row by row: no zero fill first
  for (auto row = image.begin(); row != image.end(); row += res)
    out.insert(out.end(), std::make_reverse_iterator(row + res), std::make_reverse_iterator(row));
  return out;
}

namespace {

const DeformObjectiveWeights& checked(const DeformObjectiveWeights& w) {
  for (double x : {w.laplacian, w.flatten, w.surface, w.orientation, w.completeness})
    if (!(x >= 0 && std::isfinite(x))) throw Error("deform objective: loss weights must be finite and ≥ 0");
  return w;
}

}  // namespace

DeformObjective::DeformObjective(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF,
                                 const Eigen::MatrixXd& templV, const Eigen::MatrixXi& templF,
                                 std::vector<Camera> cameras, const DeformObjectiveWeights& weights,
                                 const std::vector<bool>& surface_faces,
                                 const Eigen::MatrixXd& completeness_samples)
    : cadV_(cadV),
      cadF_(cadF),
      F_(templF),
      n_(static_cast<int>(templV.rows())),
      cameras_(std::move(cameras)),
      w_(checked(weights)),
      reg_(n_, templF),
      templV_(templV) {
  if (cameras_.empty()) throw Error("deform objective: need at least one camera");
  if (w_.surface > 0) surface_.emplace(cadV, cadF, surface_faces, w_.surface_epsilon);
  if (completeness_samples.size() > 0)
    completeness_.emplace(completeness_samples, templF, n_, w_.surface_epsilon);
  set_completeness_weight(w_.completeness);
  set_orientation_weight(w_.orientation);
}

void DeformObjective::set_completeness_weight(double w) {
  if (!(w >= 0 && std::isfinite(w))) throw Error("deform objective: loss weights must be finite and ≥ 0");
  if (w > 0 && !completeness_) throw Error("deform objective: a completeness weight without samples");
  w_.completeness = w;
}

void DeformObjective::set_completeness_mirror(bool on) {
  if (completeness_) completeness_->set_mirror(on);
}

void DeformObjective::set_completeness_query_interval(int interval) {
  if (interval < 1) throw Error("deform objective: completeness query interval must be ≥ 1");
  if (completeness_) completeness_->set_query_interval(interval);
}

void DeformObjective::set_completeness_inside_weight(double w) {
  if (!(w >= 0 && std::isfinite(w)))
    throw Error("deform objective: completeness inside weight must be finite and ≥ 0");
  if (completeness_) completeness_->set_inside_weight(w);
}

void DeformObjective::set_orientation_weight(double w) {
  if (!(w >= 0 && std::isfinite(w))) throw Error("deform objective: loss weights must be finite and ≥ 0");
  // ε: a millionth of the normalized CAD's squared size (longest side 1 there), far below any face the
  // template's 2700 faces make of it, so the barrier's cosine is exact but for collapsing faces.
  if (w > 0 && !orientation_) orientation_.emplace(templV_, F_, w_.orientation_margin, 1e-6);
  w_.orientation = w;
}

void DeformObjective::set_regularizer_weights(double laplacian, double flatten) {
  if (!(laplacian >= 0 && std::isfinite(laplacian)) || !(flatten >= 0 && std::isfinite(flatten)))
    throw Error("deform objective: loss weights must be finite and ≥ 0");
  w_.laplacian = laplacian;
  w_.flatten = flatten;
}

void DeformObjective::set_stage(int resolution, double sigma, double cull_eps, SoftRasterPath path) {
  if (resolution < 1 || !(sigma > 0) || !(cull_eps > 0 && cull_eps < 0.5))
    throw Error("deform objective: bad stage (resolution " + std::to_string(resolution) + ", sigma " +
                std::to_string(sigma) + ")");
  targets_.assign(cameras_.size(), {});
  const bool nested = omp_in_parallel() != 0;
#pragma omp parallel for schedule(dynamic) if (!nested)
  for (int v = 0; v < static_cast<int>(cameras_.size()); ++v)
    targets_[v] = hard_silhouette(cadV_, cadF_, cameras_[v], resolution);
  mirror_targets_.assign(cameras_.size(), {});
  for (size_t v = 0; v < partner_.size(); ++v)
    if (partner_[v] >= 0 && partner_[v] != static_cast<int>(v))
      mirror_targets_[v] = flip_left_right(targets_[partner_[v]], resolution);
  raster_ = SoftRasterSettings{resolution, resolution, sigma, cull_eps, path};
}

void DeformObjective::set_mirror_partners(std::vector<int> partner) {
  const int n = static_cast<int>(cameras_.size());
  if (!partner.empty() && static_cast<int>(partner.size()) != n)
    throw Error("deform objective: " + std::to_string(partner.size()) + " mirror partners for " +
                std::to_string(n) + " cameras");
  for (int v = 0; v < static_cast<int>(partner.size()); ++v)
    if (partner[v] >= n || (partner[v] >= 0 && partner[partner[v]] != v))
      throw Error("deform objective: mirror partner of view " + std::to_string(v) +
                  " is out of range or not mutual");
  partner_ = std::move(partner);
  targets_.clear();
}

void DeformObjective::set_cameras(std::vector<Camera> cameras, std::vector<int> partner) {
  if (cameras.empty()) throw Error("deform objective: need at least one camera");
  cameras_ = std::move(cameras);
  set_mirror_partners(std::move(partner));
}

void DeformObjective::set_surface_mirror(Eigen::VectorXi vertex_mirror) {
  if (vertex_mirror.size() != 0 && vertex_mirror.size() != n_)
    throw Error("deform objective: a vertex mirror map of " + std::to_string(vertex_mirror.size()) +
                " entries for " + std::to_string(n_) + " vertices");
  if (surface_) surface_->set_mirror(std::move(vertex_mirror));
}

void DeformObjective::set_surface_query_interval(int interval) {
  if (interval < 1) throw Error("deform objective: surface query interval must be ≥ 1");
  if (surface_) surface_->set_query_interval(interval);
}

int DeformObjective::stands_for(int v) const {
  return v < static_cast<int>(partner_.size()) && partner_[v] >= 0 && partner_[v] != v ? 2 : 1;
}

DeformLoss DeformObjective::evaluate(const Eigen::MatrixXd& V, const std::vector<int>& views,
                                     Eigen::MatrixXd& dE_dV) {
  if (targets_.empty()) throw Error("deform objective: evaluate() before set_stage()");
  if (V.rows() != n_ || V.cols() != 3) throw Error("deform objective: V must be n×3");
  if (views.empty()) throw Error("deform objective: no view");
  for (int v : views)
    if (v < 0 || v >= static_cast<int>(cameras_.size()))
      throw Error("deform objective: view index out of range");
  const size_t k = views.size();
  if (sil_.size() < k) sil_.resize(k), dA_.resize(k), dA_mirror_.resize(k), grad_.resize(k), loss_.resize(k);
  int stood_for = 0;
  for (int v : views) stood_for += stands_for(v);
  const double w = 1.0 / static_cast<double>(stood_for);
  const bool nested = omp_in_parallel() != 0;
#pragma omp parallel for schedule(dynamic) if (!nested)
  for (int c = 0; c < static_cast<int>(k); ++c) {
    const Camera& cam = cameras_[views[c]];
    soft_rasterize(V, F_, cam, raster_, sil_[c]);
    loss_[c] = neg_iou_loss(sil_[c].alpha, targets_[views[c]], &dA_[c], w);
    if (stands_for(views[c]) == 2) {
      loss_[c] += neg_iou_loss(sil_[c].alpha, mirror_targets_[views[c]], &dA_mirror_[c], w);
      for (size_t i = 0; i < dA_[c].size(); ++i) dA_[c][i] += dA_mirror_[c][i];
    }
    grad_[c].setZero(n_, 3);
    accumulate_soft_rasterize_backward(V, cam, sil_[c], dA_[c], grad_[c]);
  }
  DeformLoss L;
  dE_dV = Eigen::MatrixXd::Zero(n_, 3);
  for (size_t c = 0; c < k; ++c) dE_dV += grad_[c], L.iou += loss_[c] * w;
  L.laplacian = reg_.accumulate_laplacian(V, w_.laplacian, &dE_dV);
  L.flatten = reg_.accumulate_flatten(V, w_.flatten, &dE_dV);
  if (surface_) L.surface = surface_->accumulate(V, w_.surface, &dE_dV);
  if (w_.orientation > 0) L.orientation = orientation_->accumulate(V, w_.orientation, &dE_dV);
  if (w_.completeness > 0) L.completeness = completeness_->accumulate(V, w_.completeness, &dE_dV);
  L.total = L.iou + w_.laplacian * L.laplacian + w_.flatten * L.flatten + w_.surface * L.surface +
            w_.orientation * L.orientation + w_.completeness * L.completeness;
  return L;
}

}  // namespace shape
