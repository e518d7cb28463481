#pragma once
// The objective the conversion minimizes, one value and gradient per step:
//   E(V) = mean over the step's views of (1 − IoU(soft silhouette of (V, F), CAD's hard silhouette))
//        + w_lap · Laplacian(V) + w_flat · flatten(V) + w_surf · (3D term)(V) + w_or · orientation(V)
//        + w_comp · completeness(V)
// (render/soft_rasterize.h, render/neg_iou_loss.h, deform/mesh_regularizers.h, deform/surface_attraction.h,
// deform/orientation_barrier.h, deform/surface_completeness.h).
// The CAD's silhouettes (the targets) are rendered once per stage by set_stage(); buffers are reused
// across calls, so evaluate() is not const. Views are rendered in parallel with OpenMP unless called inside
// a parallel region; per-view gradients are summed in the given view order, so the result does not depend
// on the thread count.
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "libshape/deform/mesh_regularizers.h"
#include "libshape/deform/orientation_barrier.h"
#include "libshape/deform/surface_attraction.h"
#include "libshape/deform/surface_completeness.h"
#include "libshape/render/camera.h"
#include "libshape/render/soft_rasterize.h"

namespace shape {

struct DeformObjectiveWeights {
  double laplacian = 0.03, flatten = 0.0003;
  double surface = 1.0;             // 0: no 3D term
  double surface_epsilon = 0.002;   // the 3D term's ε, units of the CAD
  double orientation = 0;           // 0: no orientation barrier
  double orientation_margin = 0.1;  // the barrier's margin m (cosine between deformed and template normal)
  double completeness = 0;          // the completeness term's weight (0: none, or not yet)
};

struct DeformLoss {
  double iou = 0, laplacian = 0, flatten = 0, surface = 0, orientation = 0, completeness = 0;  // unweighted
  double total = 0;  // the weighted sum E
};

class DeformObjective {
 public:
  // cadV (m×3), cadF (k×3): the CAD, already in the frame of the cameras; templV (n×3), templF: the
  // template (closed, consistently oriented manifold; its face normals are the orientation barrier's
  // reference); cameras: the training views (≥ 1). surface_faces: the CAD faces the 3D term attracts to
  // (all when empty; unused when weights.surface = 0). completeness_samples: points of the CAD's outer
  // surface (s×3, the frame of the cameras) for the completeness term (none when empty; its weight may be
  // 0 at first and raised by set_completeness_weight, e.g. for the last stages), ε the 3D term's.
  // Throws shape::Error when cameras is empty, a weight is negative or not finite, weights.completeness > 0
  // without samples, or as MeshRegularizers, SurfaceAttraction and SurfaceCompleteness do, and as
  // OrientationBarrier does when weights.orientation > 0 (the barrier is built only when it is weighted, so
  // a template with a degenerate face serves without it).
  DeformObjective(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF, const Eigen::MatrixXd& templV,
                  const Eigen::MatrixXi& templF, std::vector<Camera> cameras,
                  const DeformObjectiveWeights& weights, const std::vector<bool>& surface_faces,
                  const Eigen::MatrixXd& completeness_samples = Eigen::MatrixXd());

  // Renders the CAD's hard silhouette in every view at resolution² and sets the soft rasterizer's σ,
  // culling ε and path (render/soft_rasterize.h; tests take finite differences of the objective on the
  // double-precision Scalar reference) for the following evaluate() calls. Throws shape::Error when
  // resolution < 1, sigma ≤ 0 or cull_eps is outside (0, 0.5).
  void set_stage(int resolution, double sigma, double cull_eps, SoftRasterPath path = SoftRasterPath::Simd);

  // E and its gradient dE/dV (n×3, overwritten) for the vertices V (n×3) seen from the cameras `views`
  // (indices, repeats allowed; the IoU term is their mean). Throws shape::Error before set_stage(), when V
  // is not n×3, `views` is empty or an index is out of range.
  DeformLoss evaluate(const Eigen::MatrixXd& V, const std::vector<int>& views, Eigen::MatrixXd& dE_dV);

  // The orientation barrier's weight for the following evaluate() calls (the final repair raises it).
  // Builds the barrier the first time w > 0. Throws shape::Error when w is negative or not finite, or as
  // OrientationBarrier does then (e.g. a degenerate template face).
  void set_orientation_weight(double w);
  // The Laplacian and flatten regularizers' weights for the following evaluate() calls (changed once a
  // shape shows thin parts, deform/deform_to_template.h). Throws shape::Error when one is negative or not
  // finite.
  void set_regularizer_weights(double laplacian, double flatten);
  // The completeness term's weight for the following evaluate() calls. Throws shape::Error when w is
  // negative or not finite, or positive without completeness samples.
  void set_completeness_weight(double w);
  // The completeness term's side alternation for a mesh kept symmetric about x = 0 and its query interval
  // (SurfaceCompleteness::set_mirror, set_query_interval). No effect without completeness samples. Throws
  // shape::Error when interval < 1.
  void set_completeness_mirror(bool on);
  void set_completeness_query_interval(int interval);
  // The completeness term's weight of samples behind the mesh (SurfaceCompleteness::set_inside_weight). No
  // effect without completeness samples. Throws shape::Error when w is negative or not finite.
  void set_completeness_inside_weight(double w);

  // Replaces the training views (≥ 1) and their mirror pairing (as set_mirror_partners; empty: none), e.g.
  // for the thin-part stages; takes effect at the next set_stage(). Throws shape::Error when cameras is
  // empty, or as set_mirror_partners does.
  void set_cameras(std::vector<Camera> cameras, std::vector<int> partner);

  const std::vector<Camera>& cameras() const { return cameras_; }
  // The current stage's target silhouette of view v (resolution², row-major, 1 inside).
  const std::vector<double>& target(int v) const { return targets_.at(v); }

  // Mirror pairing of the cameras (render/mirror_cameras.h, mirror_camera_partners: one entry per camera,
  // its partner, itself, or −1), for a mesh kept symmetric about x = 0 (deform/vertex_parametrization.h).
  // A view v with a partner p ≠ v then stands for both when evaluated: its soft silhouette is scored
  // against its own target and against p's target flipped left-right, which is what p's term would be
  // (p's render of a symmetric mesh is v's flipped; exactly so when the faces mirror onto faces). The IoU
  // term is the mean over the views stood for, so evaluating one view of each pair gives the full set's
  // loss with half the renders, and its gradient symmetrized equals the full set's (tests/test_deform.cpp).
  // Callers pass one view of a pair, not both. Empty (the default): every view stands for itself. Takes
  // effect at the next set_stage(). Throws shape::Error when the size differs from the cameras' or an entry
  // is out of range or not mutual.
  void set_mirror_partners(std::vector<int> partner);
  // The 3D term's mirror map for a mesh kept symmetric about x = 0: one nearest-point query per vertex
  // pair (SurfaceAttraction::set_mirror; exact for a CAD symmetric about x = 0). No effect without the 3D
  // term. Throws shape::Error as SurfaceAttraction::set_mirror, or when the size is neither 0 nor n.
  void set_surface_mirror(Eigen::VectorXi vertex_mirror);
  // The 3D term's nearest points queried every `interval`-th evaluate() only
  // (SurfaceAttraction::set_query_interval). No effect without the 3D term. Throws shape::Error when
  // interval < 1.
  void set_surface_query_interval(int interval);
  // Views stood for by evaluating v: 2 for a view with a partner other than itself, else 1.
  int stands_for(int v) const;
  // The current stage's flipped target of v's partner (empty when v has none or is its own).
  const std::vector<double>& mirror_target(int v) const { return mirror_targets_.at(v); }

 private:
  Eigen::MatrixXd cadV_;  // a copy: the targets are re-rendered at each stage
  Eigen::MatrixXi cadF_;
  Eigen::MatrixXi F_;
  int n_;
  std::vector<Camera> cameras_;
  DeformObjectiveWeights w_;
  MeshRegularizers reg_;
  std::optional<SurfaceAttraction> surface_;
  std::optional<SurfaceCompleteness> completeness_;
  Eigen::MatrixXd templV_;  // the barrier's reference, kept to build it when it is first weighted
  std::optional<OrientationBarrier> orientation_;
  SoftRasterSettings raster_;
  std::vector<std::vector<double>> targets_;
  std::vector<int> partner_;                         // empty: no pairing
  std::vector<std::vector<double>> mirror_targets_;  // per view: its partner's target flipped, or empty
  // Per-slot buffers of the views in one call, reused across calls.
  std::vector<SoftSilhouette> sil_;
  std::vector<std::vector<double>> dA_, dA_mirror_;
  std::vector<Eigen::MatrixXd> grad_;
  std::vector<double> loss_;
};

// The CAD's hard silhouette (1 inside, 0 outside) of (V, F) from `camera` at res² pixels, row-major.
std::vector<double> hard_silhouette(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                                    int res);

// A res² row-major image flipped left-right (column j ↔ res − 1 − j): what mirror_camera sees of a mirrored
// scene. Throws shape::Error when the size is not res².
std::vector<double> flip_left_right(const std::vector<double>& image, int res);

}  // namespace shape
