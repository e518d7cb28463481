#pragma once
// Conversion of one CAD model (a triangle soup, any topology) to the template's topology: the template is
// deformed so that its soft silhouettes (render/soft_rasterize.h) match the CAD's hard silhouettes
// (render/rasterize_faces.h) from many views, after SoftRas's demo_deform (Liu et al., ICCV 2019).
//
// The CAD is normalized first: centred on its bounding-box centre and scaled so that its longest side is
// 1 (the box [−0.5, 0.5]³, SoftRas's framing at camera distance 2.732). A symmetric conversion centres x on
// the CAD's sagittal plane instead (mesh/sagittal_plane.h; DeformOptions::mirror_plane), the box made
// symmetric about it with the larger of the two half-widths, so that it still holds the CAD. Vertices are parametrized as in
// SoftRas: v = sign(v₀)·sigmoid(logit|v₀| + displace), re-centred on a free centre c = tanh(centre), so the
// shape stays inside the unit box (−1, 1)³. The loss is the mean over views of 1 − IoU(soft, target) plus
// weighted uniform-Laplacian and flatten (dihedral) regularizers, minimized with Adam. The pieces have their
// own headers: deform/vertex_parametrization.h (the unknowns and the chain rule), deform/deform_objective.h
// (loss, regularizers and 3D term, one value and gradient) and deform/adam.h (the optimizer, lr decay);
// this function normalizes, initializes, schedules the stages and views, and measures the result. A
// symmetric conversion of a CAD that is itself not symmetric enough (DeformOptions::
// symmetry_min_cad_mirror_iou) is run again without symmetry, and that run is the result.
//
// Input: cadV (n×3, metres), cadF (m×3, indices into cadV; orientation and manifoldness irrelevant), the
// template (closed genus 0, e.g. load_template), options. Output: the template's vertices deformed and mapped
// back to the CAD frame in metres (the faces are the template's, unchanged), the normalization, the losses.
// Deterministic for given inputs and options (views are rendered in parallel with OpenMP when called
// outside a parallel region; gradients are summed in view order, so the thread count does not matter).
// Throws shape::Error when the CAD has no finite non-degenerate face, a coordinate is not finite, the
// template is not closed genus 0, an option is out of range, the loss becomes NaN, or symmetry is on and
// the template has no mirror map (e.g. SoftRas's sphere; the message says to turn symmetry off).
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "libshape/deform/clean_descent.h"
#include "libshape/deform/local_repair.h"
#include "libshape/deform/shrink_wrap.h"
#include "libshape/deform/untangle.h"
#include "libshape/mesh/sagittal_plane.h"

namespace shape {

// One stage of the schedule: `iterations` Adam steps at `resolution`² pixels with sigmoid sharpness `sigma`.
struct DeformStage {
  int resolution = 64;
  double sigma = 1e-4;
  int iterations = 2000;
};

enum class DeformInit {
  Template,           // the template scaled by 0.5 (SoftRas: a sphere of radius 0.5)
  BoundingEllipsoid,  // the template scaled per axis to the CAD's normalized bounding box (× `init_fill`)
  ShrinkWrap,         // BoundingEllipsoid, then shrink-wrapped (deform/shrink_wrap.h) onto the CAD's outer
                      // surface (the 3D term's faces): thin parts are there before the silhouette stages
  Shape,              // DeformOptions::init_shape (a mesh of the template's topology, e.g. the mean of a
                      // first pass over the set) scaled per axis to the CAD's box (× `init_fill`), so every
                      // car of a set starts from one car-shaped layout of the vertices
};

// The mesh DeformInit::Shape starts from: its vertices (n×3, the template's n; any frame and scale, only
// its shape within its bounding box is used) and the file they came from with the file's SHA-256, which
// the JSON record keeps in their place (deform/deform_options_json.h).
struct InitShape {
  Eigen::MatrixXd V;
  std::string file, sha256;
};

// Where a symmetric conversion puts its mirror plane on the CAD's width axis.
enum class MirrorPlane {
  Search,  // the CAD's sagittal plane (mesh/sagittal_plane.h, default options): robust to one-sided parts
  Box,     // the bounding box's centre (the behaviour before the search)
};

struct DeformOptions {
  // Training views: mirror_paired_sphere_cameras(views, distance, angle, view_phase) when symmetric (64 =
  // 32 mirror pairs, one camera of each rendered), sphere_cameras(...) otherwise (deform_preset's
  // non-symmetric default is 32, the default before symmetric conversion; docs/conversion.md).
  int views = 64;
  int views_per_iteration = 12;     // views per step, the next of a per-pass shuffled order (0: all)
  double camera_distance = 2.732;   // SoftRas's distance
  double viewing_angle_deg = 15.0;  // SoftRas demo_deform's half field of view
  double view_phase = 0.0;
  // Explicit training views, (distance, elevation°, azimuth°) per row, made cameras by look_at_camera
  // (deform/camera_angles.h, e.g. SoftRas's own camera.npy). Non-empty: they replace the `views`
  // Fibonacci-lattice views (`views` and `camera_distance` are then unused for training).
  std::vector<Eigen::Vector3d> camera_angles;
  // Coarse to fine. σ shrinks faster than the pixel area: the soft silhouette of a closed mesh is wider
  // than its hard one (front and back faces meet at the rim, and each adds D there), so a σ of a third of
  // a pixel (SoftRas's 1e-4 at 64²) fits a mesh about half a pixel too small; 0.1–0.2 pixel in the fine
  // stages removes that bias (measured: docs/conversion.md).
  std::vector<DeformStage> stages = {{32, 1e-4, 150}, {64, 2.5e-5, 150}, {128, 3e-6, 50}, {256, 1e-6, 50}};
  double laplacian_weight = 0.03;
  double flatten_weight = 0.0003;
  // 3D term (deform/surface_attraction.h): vertices pulled onto the CAD's outer surface, the faces some of
  // surface_views cameras (sphere_cameras at the training distance and angle, phase 0.5) see at
  // surface_resolution². Weight 0: silhouettes only, as SoftRas. ε in normalized units (longest side 1).
  double surface_weight = 1.0;
  double surface_epsilon = 0.002;
  int surface_views = 100;
  int surface_resolution = 512;
  // Symmetric conversions only: one nearest-point query per mirror pair of vertices, the partner taking
  // the mirrored answer, the side queried alternating from step to step (SurfaceAttraction::set_mirror):
  // exact for a CAD symmetric about its mirror plane (x = 0 of the normalized frame, the sagittal plane), half
  // the 3D term's cost, which after the float rasterizer is the largest part of a car's; on the nearly
  // symmetric cars it costs no IoU or Chamfer (docs/conversion.md, "Speed, fourth round"). Off: every vertex
  // queried.
  bool surface_half_queries = true;
  // The 3D term's nearest points re-queried every surface_query_interval steps, the steps between keeping
  // each vertex's last one (SurfaceAttraction::set_query_interval). 1: every step.
  int surface_query_interval = 1;
  // Completeness term (deform/surface_completeness.h): fixed points of the CAD's outer surface pull the
  // nearest point of the deforming mesh, the other direction of the 3D term (its ε, surface_epsilon).
  // completeness_samples points are drawn over the whole CAD and those the 3D term's views see kept; the
  // term is on in the last completeness_stages stages of the schedule (all of them when it has fewer; the
  // repeats of those stages and the orientation repair too), its correspondences re-queried every
  // completeness_query_interval steps and kept in between. Symmetric conversions with
  // surface_half_queries take one side's samples per query, the side alternating. Weight 0: off.
  double completeness_weight = 0.4;
  int completeness_samples = 2000;
  int completeness_stages = 4;
  int completeness_query_interval = 20;
  // The weight of completeness samples behind the face of their nearest mesh point (inside the mesh: the
  // CAD's recesses the mesh spans and parts seen through openings, which pull the mesh inwards and off the
  // silhouettes) relative to those in front (SurfaceCompleteness::set_inside_weight). 1: all alike.
  double completeness_inside_weight = 0.5;
  // Orientation barrier (deform/orientation_barrier.h): faces kept turned the way the template's are, the
  // penalty starting when the cosine between a face's normal and its template normal falls below the
  // margin. It keeps the correspondence from folding (faces flipped against the template, counted by
  // eval/mesh_quality.h), e.g. the side of a wheel facing the car's centre taken by vertices from the
  // template's side. 0: off. 0.003 leaves none on the 8 test cars at 0.0001 IoU and 0.2 mm Chamfer; stronger
  // weights during the stages cost IoU (docs/conversion.md). Faces still flipped after the stages are
  // repaired: up to orientation_repair_rounds rounds of orientation_repair_steps more steps of the last
  // stage at its final learning rate, the weight (at least 0.001) ×10 each round, until none is flipped. 0 rounds: no
  // repair.
  double orientation_weight = 0.003;
  double orientation_margin = 0.1;
  int orientation_repair_rounds = 3;
  int orientation_repair_steps = 50;
  // Stages repeat while the silhouettes are far from converged: after a stage (or a repeat of it), when the
  // mean hard-silhouette IoU over the training views at its resolution is below repeat_below_iou and the
  // last round gained at least repeat_min_gain, the stage runs again (lr restarting), at most
  // max_stage_repeats times. Thin parts (wings, frames) need many more steps to be carved out of the
  // initial ellipsoid than closed bodies do; closed bodies pass the test at once and pay only its renders.
  // 0: never repeat. 0.85: the first stage (32²) of the 8 test cars ends at 0.910–0.920, of the thin-part
  // aircraft at 0.61 (docs/conversion.md).
  double repeat_below_iou = 0.85;
  double repeat_min_gain = 0.002;
  int max_stage_repeats = 3;
  // Thin parts: once a stage round ends below repeat_below_iou (the shape has parts the ellipsoid must be
  // stretched into: wings, frames, handlebars; the test cars never do), the regularizers take these
  // weights for the rest of the conversion. The flatten term resists the sharp folds at a wing's edges
  // and is dropped; the uniform Laplacian, which also spreads vertices evenly (into the wings), is
  // raised. 0.1 / 0 (from 0.03 / 0.0003) measured best of those tried on the thin-part shapes and the
  // public aircraft. A flatten weight of 0 lets the sheets of a thin part cross (self-intersections);
  // the final repair (untangle_rounds) removes those crossings (docs/conversion.md, "Thin parts", fifth
  // round).
  double thin_laplacian_weight = 0.1;
  double thin_flatten_weight = 0.0;
  // Thin parts: stages run after the schedule's (before the orientation repair) only when a stage round
  // ended below repeat_below_iou, each once (no repeat), the training IoU measured after each as after
  // the schedule's; empty: none. 100 more steps at 256² and 100 at 512² (σ scaled by the pixel area),
  // measured best of those tried on the thin-part shapes and the public aircraft (+0.005 to +0.013 IoU at
  // +19–69 % CPU, no self-intersection added; docs/conversion.md, "Thin parts", third round). Cars never
  // run them.
  std::vector<DeformStage> thin_stages = {{256, 1e-6, 100}, {512, 2.5e-7, 100}};
  // Thin parts: once a run took the thin path, the conversion is run this many more times with the seeds
  // seed + 1, seed + 2, … (other per-step view draws and completeness samples), and of the runs that took
  // the thin path the one with the highest train_iou (at the thin stages' last resolution) is kept, the
  // earliest on a tie. Thin-part conversions vary with the seed by up to ±0.015 IoU, and the training IoU
  // orders the runs as the evaluation's views do; one restart gives most of what three give, at half
  // their cost (docs/conversion.md, "Thin parts", fifth round). 0: one run. Cars never take the thin
  // path, so they are converted once.
  int thin_restarts = 1;
  // Thin parts: after the final repair, when it left the mesh clean, this many steps of the objective at
  // the last stage (the orientation barrier back at orientation_weight) that keep it clean
  // (deform/clean_descent.h), in the vertices at this learning rate (normalized units, the CAD's longest
  // extent 1). The repairs move the edges of thin parts, which their silhouettes are made of; these steps
  // win back about half of what they cost (docs/conversion.md, "Thin parts", fifth round). 0: none.
  int thin_polish_steps = 200;
  double thin_polish_lr = 2.5e-4;
  // Thin parts: the orientation repair after the stages moves only the vertices of the defective faces
  // (flipped, or in a self-intersecting pair) and this many rings around them, in the vertices at
  // thin_polish_lr (deform/local_repair.h; orientation_repair_rounds rounds of orientation_repair_steps
  // steps, the barrier ×10 each round as in the global repair). The global repair moves the whole mesh
  // and with it the edges of thin parts; this one gained up to 0.010 IoU on the aircraft measured (none
  // on the jet) and cost a real motorcycle up to 0.008 (docs/conversion.md, "Thin parts", seventh round).
  // −1: the global repair, as without thin parts.
  int thin_repair_rings = 4;
  // The thin stages' training views when thin_views > 0: (mirror-paired) sphere cameras as the `views`
  // ones, at this distance and half field of view (normalized units, the CAD's longest extent 1); 0: the
  // schedule's views go on. The evaluation's views (eval/evaluate_conversion.h) are closer and wider than
  // the training ones: 2.2 half-diagonals at 30°, about 1.6 at 30° in these units for a flat shape.
  int thin_views = 0;
  double thin_camera_distance = 1.6;
  double thin_viewing_angle_deg = 30.0;
  // The final repair: defects the orientation repair leaves (faces still flipped, self-intersecting face
  // pairs) removed by local untangling (deform/untangle.h) for at most this many rounds; 0: not done (the
  // defects are still counted in `untangle`). A mesh without a defect is left as it is, bit for bit.
  int untangle_rounds = 60;
  // Early stopping: a stage (each round of it) ends before its `iterations` once the mean total loss of
  // its last plateau_window steps is not below that of the plateau_window steps before by at least
  // plateau_min_gain times the latter (the views differ from step to step, so single steps are too
  // noisy to compare). 0: every stage runs its steps (the default; docs/conversion.md measures it).
  int plateau_window = 0;
  double plateau_min_gain = 0.002;
  double lr = 0.01, beta1 = 0.5, beta2 = 0.99;  // Adam, as SoftRas
  double stage_end_lr = 0.1;  // within each stage lr decays (cosine) to lr · stage_end_lr; 1: constant
  DeformInit init = DeformInit::BoundingEllipsoid;
  double init_fill = 0.9;         // BoundingEllipsoid, ShrinkWrap: fraction of the half extents
  ShrinkWrapOptions shrink_wrap;  // ShrinkWrap only
  InitShape init_shape;           // Shape only
  double cull_eps = 1e-4;         // soft rasterizer: D < cull_eps skipped, D > 1 − cull_eps clamped
  unsigned seed = 0;              // drives the per-iteration view subsets
  // Mirror-symmetric conversion about the normalized CAD's plane x = 0 (its bounding-box centre on the
  // width axis): the template's mirror pairs (template/mirror_map.h) stay exact mirror images and its
  // vertices on the plane stay on it, by optimizing one set of unknowns per pair
  // (deform/vertex_parametrization.h). The training cameras are then mirror pairs
  // (render/mirror_cameras.h: mirror_paired_sphere_cameras, or the pairs found among camera_angles) and
  // one camera per pair is rendered, scored against both targets (DeformObjective::set_mirror_partners);
  // views_per_iteration still counts views, a pair counting two, so a step renders about half as many.
  // Off: the template's vertices move independently from the Fibonacci views (the behaviour before).
  bool symmetry = true;
  // Symmetric conversions of a CAD whose own mirror agreement (DeformResult::cad_mirror_iou) comes out
  // below this run again without symmetry, from half the views (as `--no-symmetry`'s default is 32 where
  // the symmetric one is 64), and the result is that run's (DeformResult::symmetry_dropped): a symmetric
  // mesh cannot follow a CAD that is not (docs/conversion.md, "Symmetric conversion"). 0: never.
  double symmetry_min_cad_mirror_iou = 0.95;
  // Symmetric conversions: the plane x = c mirrored about, the CAD's sagittal plane (Search) or its box
  // centre (Box); the normalization's centre in x is c either way, and the result records the plane and
  // the CAD's asymmetry about it (DeformResult::mirror_plane). Unused without symmetry.
  MirrorPlane mirror_plane = MirrorPlane::Search;
};

// SoftRas's demo_deform configuration: 120 views at 64×64, σ = 1e-4, 2000 iterations at a constant lr,
// template × 0.5 init, all views every step. Its own 120 cameras are not built in: without camera_angles
// (set them from SoftRas's camera.npy, deform/camera_angles.h) the Fibonacci set of sphere_cameras at the
// same distance and viewing angle stands in.
DeformOptions reference_deform_options();

// One run of a conversion that restarted (DeformOptions::thin_restarts).
struct DeformRun {
  unsigned seed = 0;
  double train_iou = 0;     // DeformResult::train_iou of the run
  bool thin_parts = false;  // the run took the thin path (only those are compared)
  bool kept = false;        // the result is this run's
};

struct DeformResult {
  Eigen::MatrixXd V;                                 // template vertices deformed, CAD frame, metres
  Eigen::MatrixXi F;                                 // the template's faces
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // normalized = (cad − center) · scale
  double scale = 1.0;
  double iou_loss = 0, laplacian_loss = 0, flatten_loss = 0, surface_loss = 0, total_loss = 0;  // last step
  int surface_faces = 0;          // CAD faces the 3D term attracts to (0 when it is off)
  double train_iou = 0;           // mean hard-silhouette IoU over the training views at the last
                                  // stage's resolution, after the last step
  int iterations = 0;             // Adam steps taken
  std::vector<int> stage_steps;   // steps taken in each stage round (fewer than the stage's when early
                                  // stopping ended it)
  std::vector<double> stage_iou;  // mean hard IoU at the stage's resolution after each stage round (only
                                  // measured when stages may repeat)
  // Symmetric conversions: the CAD's own left-right agreement at the training views, the mean over
  // mirror camera pairs of the hard-silhouette IoU between one camera's target and its partner's flipped
  // (1 for a CAD symmetric about the plane; at the last stage's resolution); −1 when no pair was used.
  double cad_mirror_iou = -1;
  // The symmetric run's cad_mirror_iou was below DeformOptions::symmetry_min_cad_mirror_iou, so this is
  // the run without symmetry (cad_mirror_iou keeps the symmetric run's figure, mirror_plane is absent,
  // runs are the second run's; seconds and cpu_seconds count both).
  bool symmetry_dropped = false;
  // Symmetric conversions: the plane mirrored about (offset, CAD frame, metres) with the CAD's box centre
  // and its asymmetry figures there (mesh/sagittal_plane.h: sagittal_plane, or sagittal_plane_at the box
  // centre for MirrorPlane::Box); absent otherwise.
  std::optional<SagittalPlane> mirror_plane;
  int flipped_before_repair = 0;  // faces flipped against the template after the stages
  int repair_steps = 0;           // Adam steps of the final orientation repair (part of `iterations`)
  // The thin parts' local orientation repair (deform/local_repair.h, max_displacement in metres), run in
  // place of the global one; zeros when none ran.
  LocalRepairResult local_repair;
  bool thin_parts = false;        // a stage round ended below repeat_below_iou: thin-part weights used
  UntangleResult untangle;        // the final repair: what it found and did (max_displacement in metres)
  // Every run, in the order run (the first with `seed` itself), when thin_restarts > 0 and the first run
  // took the thin path; empty otherwise. The other fields are the kept run's, but for the times.
  std::vector<DeformRun> runs;
  // The thin parts' clean descent after the final repair (steps part of `iterations`); zeros when none ran.
  CleanDescentResult polish;
  double seconds = 0;      // wall time of the optimization (all runs)
  double cpu_seconds = 0;  // CPU time of the calling thread (all of it when views run serially,
                           // as inside a parallel loop over cars; all runs)
};

// Throws shape::Error naming the option when one is out of range: views < 1, views_per_iteration < 0, no
// stage, a stage's resolution outside [4, 4096], σ not > 0 or iterations < 0, lr not positive and finite,
// β outside [0, 1), a weight negative or not finite, camera_distance not positive, viewing angle outside
// (0, 90), view_phase not finite, cull_eps outside [0, 0.5), the 3D term on with ε not > 0, surface_views
// < 1, surface_resolution outside [4, 4096] or surface_query_interval < 1, the completeness term on with
// completeness_samples, completeness_stages or completeness_query_interval < 1 or
// completeness_inside_weight negative or not finite, plateau_window < 0, plateau_min_gain negative or not finite,
// stage_end_lr outside (0, 1], a thin stage out of range as a stage, thin_views < 0, thin_camera_distance not
// positive and finite, thin_viewing_angle_deg outside (0, 90), a camera angle not finite or at distance ≤ 0, repeat_below_iou outside
// [0, 1], repeat_min_gain negative or not finite, max_stage_repeats < 0, a thin-part weight negative or not
// finite, untangle_rounds < 0, thin_restarts < 0, thin_polish_steps < 0, thin_polish_lr not positive and
// finite, thin_repair_rings < −1, init_fill outside (0, 1), or the
// shrink wrap on with iterations < 0, step outside (0, 1] or relax outside [0, 1], orientation_margin
// outside [0, 1), orientation_repair_rounds or orientation_repair_steps < 0, or init Shape with an
// init_shape that is not finite, has fewer than 4 vertices or a flat bounding box (deform_to_template also
// throws when its vertex count is not the template's).
// deform_to_template checks its options with it; callers that convert many cars check once up front.
void validate_deform_options(const DeformOptions& options);

DeformResult deform_to_template(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF,
                                const Eigen::MatrixXd& templV, const Eigen::MatrixXi& templF,
                                const DeformOptions& options = DeformOptions());

}  // namespace shape
