#include "libshape/deform/deform_to_template.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <numeric>
#include <random>
#include <string>

#include <omp.h>
#include <Eigen/Geometry>

#include "libshape/core/error.h"
#include "libshape/core/thread_cpu_seconds.h"
#include "libshape/deform/adam.h"
#include "libshape/deform/camera_angles.h"
#include "libshape/deform/clean_descent.h"
#include "libshape/deform/deform_objective.h"
#include "libshape/deform/local_repair.h"
#include "libshape/deform/loss_plateau.h"
#include "libshape/deform/untangle.h"
#include "libshape/deform/vertex_parametrization.h"
#include "libshape/eval/mesh_quality.h"
#include "libshape/mesh/mesh_info.h"
#include "libshape/mesh/outer_surface.h"
#include "libshape/render/camera.h"
#include "libshape/render/mirror_cameras.h"
#include "libshape/render/neg_iou_loss.h"
#include "libshape/template/mirror_map.h"

namespace shape {
namespace {

// Bounding box of the vertices the CAD's non-degenerate faces use; throws when there is none.
void cad_bounds(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::Vector3d& lo,
                Eigen::Vector3d& hi) {
  if (V.cols() != 3 || F.cols() != 3) throw Error("deform: CAD must be n×3 vertices and m×3 faces");
  if (F.rows() == 0) throw Error("deform: CAD has no faces");
  if (!V.allFinite()) throw Error("deform: CAD has a non-finite vertex coordinate");
  if (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()) throw Error("deform: CAD face index out of range");
  lo.setConstant(INFINITY);
  hi.setConstant(-INFINITY);
  const double extent = (V.colwise().maxCoeff() - V.colwise().minCoeff()).maxCoeff();
  long good = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    if (!((b - a).cross(c - a).norm() > 1e-12 * extent * extent)) continue;
    ++good;
    for (const auto& p : {a, b, c}) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  }
  if (good == 0) throw Error("deform: CAD has no non-degenerate face");
}

// The initial shape v₀ strictly inside the unit box: the template centred and scaled to half extent 0.5
// (SoftRas: the unit sphere × 0.5), or to the CAD's normalized bounding box × init_fill.
Eigen::MatrixXd initial_shape(const Eigen::MatrixXd& templV, const Eigen::Vector3d& half,
                              const DeformOptions& o) {
  const Eigen::MatrixXd& S = o.init == DeformInit::Shape ? o.init_shape.V : templV;
  if (S.rows() != templV.rows())
    throw Error("deform: the initial shape " + o.init_shape.file + " has " + std::to_string(S.rows()) +
                " vertices, the template " + std::to_string(templV.rows()));
  const Eigen::RowVector3d tlo = S.colwise().minCoeff(), thi = S.colwise().maxCoeff();
  Eigen::MatrixXd V0 = S.rowwise() - 0.5 * (tlo + thi);
  for (int k = 0; k < 3; ++k) {
    const double target = o.init == DeformInit::Template ? 0.5 : o.init_fill * half[k];
    V0.col(k) *= target / (0.5 * (thi[k] - tlo[k]));
  }
  return V0;
}

// The views of each step: all of them, or the next `batch` of an order reshuffled after each pass.
class ViewSampler {
 public:
  ViewSampler(int views, int per_step, unsigned seed)
      : order_(views), batch_(per_step > 0 ? std::min(per_step, views) : views), rng_(seed) {
    std::iota(order_.begin(), order_.end(), 0);
    cursor_ = order_.size();
  }
  std::vector<int> next() {
    if (batch_ == static_cast<int>(order_.size())) return order_;
    std::vector<int> chosen;
    for (int b = 0; b < batch_; ++b) {
      if (cursor_ == order_.size()) std::shuffle(order_.begin(), order_.end(), rng_), cursor_ = 0;
      chosen.push_back(order_[cursor_++]);
    }
    return chosen;
  }

 private:
  std::vector<int> order_;
  int batch_;
  std::mt19937 rng_;
  size_t cursor_;
};

}  // namespace

void validate_deform_options(const DeformOptions& o) {
  if (o.views < 1) throw Error("deform: need at least one view, got " + std::to_string(o.views));
  if (o.views_per_iteration < 0) throw Error("deform: views per iteration must be ≥ 0");
  for (const auto& a : o.camera_angles)
    if (!a.allFinite() || !(a.x() > 0))
      throw Error("deform: a camera angle is not finite or its distance ≤ 0");
  if (o.stages.empty()) throw Error("deform: the schedule has no stage");
  std::vector<DeformStage> all_stages = o.stages;
  all_stages.insert(all_stages.end(), o.thin_stages.begin(), o.thin_stages.end());
  for (const auto& s : all_stages)
    if (s.resolution < 4 || s.resolution > 4096 || !(s.sigma > 0) || s.iterations < 0)
      throw Error("deform: bad stage (resolution " + std::to_string(s.resolution) + ", sigma " +
                  std::to_string(s.sigma) + ", iterations " + std::to_string(s.iterations) + ")");
  if (!(o.lr > 0 && std::isfinite(o.lr)) || !(o.beta1 >= 0 && o.beta1 < 1) || !(o.beta2 >= 0 && o.beta2 < 1))
    throw Error("deform: bad Adam parameters");
  for (double w : {o.laplacian_weight, o.flatten_weight, o.surface_weight, o.orientation_weight,
                   o.thin_laplacian_weight, o.thin_flatten_weight, o.completeness_weight})
    if (!(w >= 0) || !std::isfinite(w)) throw Error("deform: loss weights must be finite and ≥ 0");
  if (!(o.camera_distance > 0) || !std::isfinite(o.camera_distance))
    throw Error("deform: camera_distance must be positive and finite");
  if (o.thin_views < 0 || !(o.thin_camera_distance > 0) || !std::isfinite(o.thin_camera_distance) ||
      !(o.thin_viewing_angle_deg > 0 && o.thin_viewing_angle_deg < 90))
    throw Error(
        "deform: thin_views must be ≥ 0, thin_camera_distance positive and finite, "
        "thin_viewing_angle_deg in (0, 90)");
  if (!(o.viewing_angle_deg > 0 && o.viewing_angle_deg < 90))
    throw Error("deform: viewing_angle_deg must be in (0, 90)");
  if (!std::isfinite(o.view_phase)) throw Error("deform: view_phase must be finite");
  if (!(o.cull_eps >= 0 && o.cull_eps < 0.5)) throw Error("deform: cull_eps must be in [0, 0.5)");
  if (o.surface_weight > 0 && (!(o.surface_epsilon > 0) || o.surface_views < 1 || o.surface_resolution < 4 ||
                               o.surface_resolution > 4096 || o.surface_query_interval < 1))
    throw Error(
        "deform: bad surface term (epsilon must be > 0, views ≥ 1, resolution in [4, 4096], query interval "
        "≥ 1)");
  if (o.completeness_weight > 0 &&
      (o.completeness_samples < 1 || o.completeness_stages < 1 || o.completeness_query_interval < 1 ||
       !(o.completeness_inside_weight >= 0) || !std::isfinite(o.completeness_inside_weight)))
    throw Error(
        "deform: bad completeness term (samples, stages and query interval must be ≥ 1, the inside weight "
        "finite and ≥ 0)");
  if (!(o.orientation_margin >= 0 && o.orientation_margin < 1) || o.orientation_repair_rounds < 0 ||
      o.orientation_repair_steps < 0)
    throw Error("deform: orientation_margin must be in [0, 1), the repair's rounds and steps ≥ 0");
  if (!(o.stage_end_lr > 0 && o.stage_end_lr <= 1)) throw Error("deform: stage_end_lr must be in (0, 1]");
  if (!(o.repeat_below_iou >= 0 && o.repeat_below_iou <= 1) || !(o.repeat_min_gain >= 0) ||
      !std::isfinite(o.repeat_min_gain) || o.max_stage_repeats < 0 || o.untangle_rounds < 0 ||
      o.thin_restarts < 0 || o.thin_polish_steps < 0)
    throw Error(
        "deform: repeat_below_iou must be in [0, 1], repeat_min_gain finite and ≥ 0, max_stage_repeats, "
        "untangle_rounds, thin_restarts and thin_polish_steps ≥ 0");
  if (!(o.symmetry_min_cad_mirror_iou >= 0 && o.symmetry_min_cad_mirror_iou <= 1))
    throw Error("deform: symmetry_min_cad_mirror_iou must be in [0, 1]");
  if (!(o.thin_polish_lr > 0) || !std::isfinite(o.thin_polish_lr))
    throw Error("deform: thin_polish_lr must be positive and finite");
  if (o.thin_repair_rings < -1) throw Error("deform: thin_repair_rings must be ≥ −1");
  if (o.plateau_window < 0 || !(o.plateau_min_gain >= 0) || !std::isfinite(o.plateau_min_gain))
    throw Error("deform: plateau_window must be ≥ 0 and plateau_min_gain finite and ≥ 0");
  if (!(o.init_fill > 0 && o.init_fill < 1)) throw Error("deform: init_fill must be in (0, 1)");
  if (o.init == DeformInit::Shape) {
    const Eigen::MatrixXd& S = o.init_shape.V;
    if (S.rows() < 4 || S.cols() != 3 || !S.allFinite() ||
        !((S.colwise().maxCoeff() - S.colwise().minCoeff()).minCoeff() > 0))
      throw Error("deform: the initial shape " + o.init_shape.file +
                  " must be n×3, finite, with at least 4 vertices and a box of non-zero extent");
  }
  if (o.init == DeformInit::ShrinkWrap &&
      (o.shrink_wrap.iterations < 0 || !(o.shrink_wrap.step > 0 && o.shrink_wrap.step <= 1) ||
       !(o.shrink_wrap.relax >= 0 && o.shrink_wrap.relax <= 1)))
    throw Error("deform: bad shrink wrap (iterations ≥ 0, step in (0, 1], relax in [0, 1])");
}

DeformOptions reference_deform_options() {
  DeformOptions o;
  o.views = 120;
  o.views_per_iteration = 0;
  o.stages = {{64, 1e-4, 2000}};
  o.init = DeformInit::Template;
  o.stage_end_lr = 1.0;
  o.surface_weight = 0.0;
  o.completeness_weight = 0.0;
  o.repeat_below_iou = 0.0;  // SoftRas's fixed 2000 steps
  o.orientation_weight = 0.0;
  o.orientation_repair_rounds = 0;
  o.untangle_rounds = 0;  // SoftRas repairs nothing: the baseline keeps its defects, counted
  return o;
}

namespace {

// One run of the conversion (deform_to_template without the restarts); o is validated.
DeformResult deform_once(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF,
                         const Eigen::MatrixXd& templV, const Eigen::MatrixXi& templF,
                         const DeformOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = thread_cpu_seconds();
  Eigen::Vector3d lo, hi;
  cad_bounds(cadV, cadF, lo, hi);
  validate_closed_genus0(templV, templF, "template");

  DeformResult r;
  r.center = 0.5 * (lo + hi);
  Eigen::Vector3d extent = hi - lo;
  if (o.symmetry) {
    // The mirror plane is the normalization's x = 0; the box is widened to be symmetric about it.
    const SagittalPlaneOptions sagittal;
    r.mirror_plane = o.mirror_plane == MirrorPlane::Search
                         ? sagittal_plane(cadV, cadF, sagittal, "deform: CAD")
                         : sagittal_plane_at(cadV, cadF, r.center.x(), sagittal, "deform: CAD");
    if (r.mirror_plane->offset != r.center.x()) {
      r.center.x() = r.mirror_plane->offset;
      extent.x() = 2 * std::max(hi.x() - r.center.x(), r.center.x() - lo.x());
    }
  }
  r.scale = 1.0 / extent.maxCoeff();
  const Eigen::MatrixXd cadN = (cadV.rowwise() - r.center.transpose()) * r.scale;
  const Eigen::Vector3d half = 0.5 * extent * r.scale;

  Eigen::MatrixXd V0 = initial_shape(templV, half, o);
  std::vector<bool> surface_faces;
  Eigen::MatrixXd completeness_samples;
  const bool completeness = o.completeness_weight > 0;
  if (o.surface_weight > 0 || o.init == DeformInit::ShrinkWrap || completeness) {
    // Face visibility for the 3D term; the visible candidate samples for the completeness term (without
    // it, the few candidates drawn are not used; their number does not change the faces seen).
    OuterSurface outer = outer_surface(
        cadN, cadF, sphere_cameras(o.surface_views, o.camera_distance, o.viewing_angle_deg, 0.5),
        o.surface_resolution, completeness ? o.completeness_samples : 64, o.seed, 0.0);
    surface_faces = std::move(outer.face_seen);
    if (completeness) completeness_samples = std::move(outer.samples.points);
    if (o.surface_weight > 0)
      r.surface_faces = static_cast<int>(std::count(surface_faces.begin(), surface_faces.end(), true));
  }
  if (o.init == DeformInit::ShrinkWrap) {
    const ClosestPointTree outer(cadN, cadF, surface_faces, "deform: shrink wrap");
    Eigen::MatrixXd wrapped;
    shrink_wrap(V0, templF, outer, o.shrink_wrap, wrapped);
    V0 = wrapped;
  }
  Eigen::VectorXi mirror;
  if (o.symmetry) {
    const MirrorMap m = mirror_map(templV, templF);
    if (!m.symmetric())
      throw Error("deform: symmetric conversion needs a mirror-symmetric template, and this one is not (" +
                  m.reason + "); turn symmetry off (shapekit --no-symmetry)");
    mirror = m.vertex;
  }
  VertexParametrization par(V0, mirror);
  std::vector<Camera> cameras;
  if (!o.camera_angles.empty())
    cameras = cameras_from_angles(o.camera_angles, o.viewing_angle_deg);
  else if (o.symmetry)
    cameras = mirror_paired_sphere_cameras(o.views, o.camera_distance, o.viewing_angle_deg, o.view_phase);
  else
    cameras = sphere_cameras(o.views, o.camera_distance, o.viewing_angle_deg, o.view_phase);
  // The views rendered: all, or one of each mirror pair (the smaller index) and every unpaired view; and
  // the views per step among them.
  std::vector<int> rendered;
  std::vector<int> partner;
  int per_step = 0;
  const auto pair_views = [&](const std::vector<Camera>& cams) {
    rendered.clear();
    partner.clear();
    if (o.symmetry) partner = mirror_camera_partners(cams);
    for (int v = 0; v < static_cast<int>(cams.size()); ++v)
      if (partner.empty() || partner[v] < 0 || partner[v] >= v) rendered.push_back(v);
    per_step = o.views_per_iteration == 0
                   ? 0
                   : std::max(1, static_cast<int>(std::lround(static_cast<double>(o.views_per_iteration) *
                                                              rendered.size() / cams.size())));
  };
  pair_views(cameras);
  DeformObjective objective(
      cadN, cadF, templV, templF, std::move(cameras),
      DeformObjectiveWeights{o.laplacian_weight, o.flatten_weight, o.surface_weight, o.surface_epsilon,
                             o.orientation_weight, o.orientation_margin},
      surface_faces, completeness_samples);
  objective.set_mirror_partners(partner);
  objective.set_completeness_mirror(o.symmetry && o.surface_half_queries);
  objective.set_completeness_query_interval(o.completeness_query_interval);
  objective.set_completeness_inside_weight(o.completeness_inside_weight);
  if (o.symmetry && o.surface_half_queries) objective.set_surface_mirror(mirror);
  objective.set_surface_query_interval(o.surface_query_interval);
  ViewSampler sampler(static_cast<int>(rendered.size()), per_step, o.seed);
  const auto next_views = [&] {
    std::vector<int> views = sampler.next();
    for (int& v : views) v = rendered[v];
    return views;
  };

  Eigen::MatrixXd displace = Eigen::MatrixXd::Zero(par.unknowns(), 3), centre = Eigen::MatrixXd::Zero(1, 3);
  Adam adam_d(o.beta1, o.beta2), adam_c(o.beta1, o.beta2);
  Eigen::MatrixXd V, gradV, g_disp, g_c;
  DeformLoss loss;
  // V's hard silhouettes against the stage's targets, a rendered view of a pair scored against both.
  const auto stage_iou = [&](int res) {
    const std::vector<Camera>& cams = objective.cameras();
    std::vector<double> iou(rendered.size());
#pragma omp parallel for schedule(dynamic) if (omp_in_parallel() == 0)
    for (int c = 0; c < static_cast<int>(rendered.size()); ++c) {
      const int v = rendered[c];
      const std::vector<double> mask = hard_silhouette(V, templF, cams[v], res);
      iou[c] = 1.0 - neg_iou_loss(mask, objective.target(v));
      if (objective.stands_for(v) == 2) iou[c] += 1.0 - neg_iou_loss(mask, objective.mirror_target(v));
    }
    return std::accumulate(iou.begin(), iou.end(), 0.0) / static_cast<double>(cams.size());
  };
  // One stage and its repeats (repeats only where `may_repeat`; the thin-part stages do not repeat).
  const auto run_stage = [&](const DeformStage& stage, bool may_repeat) {
    objective.set_stage(stage.resolution, stage.sigma, o.cull_eps);
    for (int round = 0;; ++round) {
      std::vector<double> step_loss;
      for (int it = 0; it < stage.iterations; ++it) {
        par.forward(displace, centre, V);
        loss = objective.evaluate(V, next_views(), gradV);
        if (!std::isfinite(loss.total) || !gradV.allFinite())
          throw Error("deform: optimization diverged (loss " + std::to_string(loss.total) + ") at step " +
                      std::to_string(r.iterations));
        par.backward(gradV, g_disp, g_c);
        // Cosine decay within each stage: the final steps stop jittering.
        const double lr = cosine_decay_lr(o.lr, o.stage_end_lr, it, stage.iterations);
        adam_d.step(displace, g_disp, lr);
        adam_c.step(centre, g_c, lr);
        ++r.iterations;
        step_loss.push_back(loss.total);
        if (loss_plateaued(step_loss, o.plateau_window, o.plateau_min_gain)) break;
      }
      r.stage_steps.push_back(static_cast<int>(step_loss.size()));
      if (!(o.repeat_below_iou > 0) || stage.iterations == 0) break;
      par.forward(displace, centre, V);
      r.stage_iou.push_back(stage_iou(stage.resolution));
      const double iou = r.stage_iou.back();
      if (!r.thin_parts && iou < o.repeat_below_iou) {
        // Thin parts: the surface must stretch into them and fold sharply at their edges.
        r.thin_parts = true;
        objective.set_regularizer_weights(o.thin_laplacian_weight, o.thin_flatten_weight);
      }
      const bool gaining = round == 0 || iou - r.stage_iou[r.stage_iou.size() - 2] >= o.repeat_min_gain;
      if (!may_repeat || iou >= o.repeat_below_iou || !gaining || round >= o.max_stage_repeats) break;
    }
  };
  int last_resolution = o.stages.empty() ? 0 : o.stages.back().resolution;
  for (size_t s = 0; s < o.stages.size(); ++s) {
    if (completeness && s + o.completeness_stages >= o.stages.size())
      objective.set_completeness_weight(o.completeness_weight);
    run_stage(o.stages[s], true);
  }
  if (r.thin_parts && !o.thin_stages.empty() && o.thin_views > 0) {
    // The thin stages' own views (closer, wider: nearer the evaluation's), the sampler restarted on them.
    std::vector<Camera> thin =
        o.symmetry
            ? mirror_paired_sphere_cameras(o.thin_views, o.thin_camera_distance, o.thin_viewing_angle_deg,
                                           o.view_phase)
            : sphere_cameras(o.thin_views, o.thin_camera_distance, o.thin_viewing_angle_deg, o.view_phase);
    pair_views(thin);
    objective.set_cameras(std::move(thin), partner);
    sampler = ViewSampler(static_cast<int>(rendered.size()), per_step, o.seed);
  }
  if (r.thin_parts)
    for (const DeformStage& stage : o.thin_stages) {
      run_stage(stage, false);
      last_resolution = stage.resolution;
    }
  par.forward(displace, centre, V);
  r.flipped_before_repair = count_flipped_faces(templV, V, templF);
  const bool repair = r.flipped_before_repair > 0 && o.orientation_repair_rounds > 0 &&
                      o.orientation_repair_steps > 0 && !o.stages.empty();
  if (repair && r.thin_parts && o.thin_repair_rings >= 0) {
    LocalRepairOptions local;
    local.rounds = o.orientation_repair_rounds;
    local.steps = o.orientation_repair_steps;
    local.rings = o.thin_repair_rings;
    local.lr = o.thin_polish_lr;
    local.beta1 = o.beta1;
    local.beta2 = o.beta2;
    std::vector<double> weights;  // ×10 a round, as the global repair raises it
    for (double w = std::max(o.orientation_weight, 1e-3); static_cast<int>(weights.size()) < local.rounds;)
      weights.push_back(w *= 10);
    const RoundObjective raised = [&](const Eigen::MatrixXd& X, int round, Eigen::MatrixXd& G) {
      objective.set_orientation_weight(weights[round]);
      loss = objective.evaluate(X, next_views(), G);
      return loss.total;
    };
    Eigen::MatrixXd repaired;
    r.local_repair = local_orientation_repair(V, templF, templV, mirror, local, raised, repaired);
    r.local_repair.max_displacement /= r.scale;  // normalized units → metres
    r.iterations += r.local_repair.steps, r.repair_steps += r.local_repair.steps;
    V = repaired;
  } else if (repair) {
    double weight = std::max(o.orientation_weight, 1e-3);
    const double lr = o.lr * o.stage_end_lr;
    for (int round = 0; round < o.orientation_repair_rounds; ++round) {
      weight *= 10;
      objective.set_orientation_weight(weight);
      for (int it = 0; it < o.orientation_repair_steps; ++it) {
        loss = objective.evaluate(V, next_views(), gradV);
        if (!std::isfinite(loss.total) || !gradV.allFinite())
          throw Error("deform: orientation repair diverged (loss " + std::to_string(loss.total) + ")");
        par.backward(gradV, g_disp, g_c);
        adam_d.step(displace, g_disp, lr);
        adam_c.step(centre, g_c, lr);
        par.forward(displace, centre, V);
        ++r.iterations, ++r.repair_steps;
      }
      if (count_flipped_faces(templV, V, templF) == 0) break;
    }
  }
  {
    UntangleOptions u;
    u.rounds = o.untangle_rounds;
    Eigen::MatrixXd clean;
    r.untangle = untangle(V, templF, templV, mirror, u, clean);
    r.untangle.max_displacement /= r.scale;  // normalized units → metres
    V = clean;
  }
  if (r.thin_parts && o.thin_polish_steps > 0 && r.untangle.clean()) {
    // The repairs moved vertices without regard to the silhouettes: back down the objective, clean.
    objective.set_orientation_weight(o.orientation_weight);
    CleanDescentOptions polish;
    polish.steps = o.thin_polish_steps;
    polish.lr = o.thin_polish_lr;
    polish.beta1 = o.beta1;
    polish.beta2 = o.beta2;
    const ObjectiveGradient gradient = [&](const Eigen::MatrixXd& X, Eigen::MatrixXd& G) {
      loss = objective.evaluate(X, next_views(), G);
      return loss.total;
    };
    Eigen::MatrixXd polished;
    r.polish = clean_descent(V, templF, templV, mirror, polish, gradient, polished);
    r.iterations += r.polish.steps;
    V = polished;
  }
  r.iou_loss = loss.iou;
  r.laplacian_loss = loss.laplacian;
  r.flatten_loss = loss.flatten;
  r.surface_loss = loss.surface;
  r.total_loss = loss.total;
  if (!V.allFinite()) throw Error("deform: optimization produced non-finite vertices");

  const int res = last_resolution;
  const std::vector<Camera>& cams = objective.cameras();
  std::vector<double> iou(cams.size());
  const bool nested = omp_in_parallel() != 0;
#pragma omp parallel for schedule(dynamic) if (!nested)
  for (int v = 0; v < static_cast<int>(cams.size()); ++v)
    iou[v] = 1.0 - neg_iou_loss(hard_silhouette(V, templF, cams[v], res), objective.target(v));
  r.train_iou = std::accumulate(iou.begin(), iou.end(), 0.0) / static_cast<double>(iou.size());
  double pair_iou = 0;
  int pairs = 0;
  for (int v : rendered)
    if (objective.stands_for(v) == 2)
      pair_iou += 1.0 - neg_iou_loss(objective.target(v), objective.mirror_target(v)), ++pairs;
  if (pairs > 0) r.cad_mirror_iou = pair_iou / pairs;

  r.V = (V / r.scale).rowwise() + r.center.transpose();
  r.F = templF;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_seconds = thread_cpu_seconds() - c0;
  return r;
}

// One conversion with its thin-part restarts (DeformOptions::thin_restarts).
DeformResult deform_with_restarts(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF,
                                  const Eigen::MatrixXd& templV, const Eigen::MatrixXi& templF,
                                  const DeformOptions& o) {
  DeformResult best = deform_once(cadV, cadF, templV, templF, o);
  if (!best.thin_parts || o.thin_restarts == 0) return best;
  double seconds = best.seconds, cpu_seconds = best.cpu_seconds;
  std::vector<DeformRun> runs = {{o.seed, best.train_iou, true, true}};
  DeformOptions again = o;
  for (int k = 1; k <= o.thin_restarts; ++k) {
    again.seed = o.seed + static_cast<unsigned>(k);  // wraps around, as unsigned arithmetic does
    DeformResult r = deform_once(cadV, cadF, templV, templF, again);
    seconds += r.seconds, cpu_seconds += r.cpu_seconds;
    runs.push_back({again.seed, r.train_iou, r.thin_parts, false});
    if (r.thin_parts && r.train_iou > best.train_iou) {
      for (DeformRun& run : runs) run.kept = false;
      runs.back().kept = true;
      best = std::move(r);
    }
  }
  best.runs = std::move(runs);
  best.seconds = seconds;
  best.cpu_seconds = cpu_seconds;
  return best;
}

}  // namespace

DeformResult deform_to_template(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF,
                                const Eigen::MatrixXd& templV, const Eigen::MatrixXi& templF,
                                const DeformOptions& o) {
  validate_deform_options(o);
  DeformResult r = deform_with_restarts(cadV, cadF, templV, templF, o);
  if (!o.symmetry || r.cad_mirror_iou < 0 || r.cad_mirror_iou >= o.symmetry_min_cad_mirror_iou) return r;
  DeformOptions off = o;
  off.symmetry = false;
  off.views = std::max(1, o.views / 2);
  DeformResult a = deform_with_restarts(cadV, cadF, templV, templF, off);
  a.cad_mirror_iou = r.cad_mirror_iou;
  a.symmetry_dropped = true;
  a.seconds += r.seconds;
  a.cpu_seconds += r.cpu_seconds;
  return a;
}

}  // namespace shape
