#pragma once
// How well a converted mesh reproduces its CAD model: ApolloCar3D's shape measure (mean silhouette IoU over
// fixed viewpoints) and surface distances to the CAD's outer surface, in metres.
//
// Frame: both meshes are in the CAD's frame, in metres. The cameras are fixed by the CAD alone: they look at
// the centre c of the CAD's bounding box from distance camera_distance · r, r = half the box's diagonal (the
// radius of a sphere around the whole CAD), so both meshes are seen by the same cameras and the framing does
// not depend on the car's size. With the defaults (2.2 r, 30° half field of view) the CAD's bounding sphere
// subtends at most 27° from the centre of the image: the car fills most of the frame and stays inside it.
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "libshape/core/camera.h"
#include "libshape/eval/view_iou.h"

namespace shape {

struct EvalOptions {
  // Silhouette IoU: sphere_cameras(views, camera_distance · r, viewing_angle_deg, phase). The phase rotates
  // the lattice away from the training views' (phase 0), so no evaluation view is a training view.
  int views = 100;
  int resolution = 256;             // IoU image size in pixels (square)
  double camera_distance = 2.2;     // in units of r
  double viewing_angle_deg = 30.0;  // half field of view
  double phase = 0.5;
  // Outer CAD surface (mesh/outer_surface.h): visibility_views cameras on the same sphere at
  // visibility_resolution, depth tolerance in units of r (0.005 r ≈ 1.3 cm on a 4.6 m car, about one
  // pixel's footprint at that resolution).
  int visibility_views = 200;
  int visibility_resolution = 512;
  double depth_tolerance = 0.005;
  // Surface distances: mesh_samples points on the converted mesh; cad_candidates points on the whole CAD,
  // of which the visible ones are the outer-surface samples.
  int mesh_samples = 20000;
  int cad_candidates = 40000;
  std::uint64_t seed = 1;
};

struct ShapeEval {
  double iou = 0;           // mean over the views
  double iou_min = 0;       // worst view
  double accuracy = 0;      // mean distance, converted-mesh samples → CAD outer faces (m)
  double completeness = 0;  // mean distance, CAD outer samples → converted mesh (m)
  double chamfer = 0;       // (accuracy + completeness) / 2 (m)
  double hausdorff95 = 0;   // max of the two directed 95th-percentile distances (m)
  int mesh_samples = 0;
  int cad_outer_samples = 0;
  double cad_area = 0;        // whole CAD surface (m²)
  double cad_outer_area = 0;  // its visible part (estimate, m²)
  // Pairs of intersecting faces of the converted mesh (mesh_quality.h); empty when (V, F) is not a manifold
  // surface mesh, which CGAL's test needs.
  std::optional<int> self_intersections;
  // Faces turned over against the template (mesh_quality.h); set by evaluate_pairs when given a template.
  std::optional<int> flipped_faces;
  double seconds = 0;  // wall time of this evaluation
};

// The evaluation's framing of a CAD model: the centre of the bounding box of the vertices its faces use,
// and half that box's diagonal. cadF must index cadV (validate_mesh_data). Throws shape::Error when the
// box has zero or non-finite extent.
struct CadFraming {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0;
};
CadFraming cad_framing(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF);

// The evaluation's n cameras: sphere_cameras at camera_distance · radius with options' viewing angle and
// phase, looking at the framing's centre. Throws as sphere_cameras.
std::vector<Camera> cameras_around(const CadFraming& framing, int n, const EvalOptions& options);

// Throws shape::Error naming the option when one is out of range: views < 1, resolution outside [1, 8192],
// camera_distance not > 1 or not finite, viewing angle outside (0, 90), phase outside [0, 1),
// visibility_views < 1, visibility_resolution outside [1, 8192], depth_tolerance negative or not finite,
// mesh_samples or cad_candidates < 1. evaluate_conversion checks its options with it.
void validate_eval_options(const EvalOptions& options);

// Evaluates the converted mesh (V, F) against the CAD (cadV, cadF), both in the CAD's frame in metres.
// Deterministic for given options (fixed seed; independent of the thread count). With `views` given, it is
// overwritten with the silhouette IoU's record of each view (eval/view_iou.h), in camera order.
// Throws shape::Error when either mesh is malformed (validate_mesh_data), an option is out of range, the
// CAD's bounding box has zero extent or its faces no area, or a view sees neither mesh.
ShapeEval evaluate_conversion(const Eigen::MatrixXd& cadV, const Eigen::MatrixXi& cadF,
                              const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                              const EvalOptions& options = {}, std::vector<ViewIoU>* views = nullptr);

}  // namespace shape
