#pragma once
// One evaluation view's silhouette agreement, for finding where a conversion loses IoU (`shapekit eval
// --per-view`): the view's direction and whether its lost pixels are the mesh's (too fat, false positives)
// or the CAD's (parts missing, false negatives).
#include <vector>

#include <Eigen/Core>

#include "libshape/core/camera.h"
#include "libshape/eval/silhouette_iou.h"

namespace shape {

struct ViewIoU {
  int view = 0;  // index in the evaluation's camera list (cameras_around)
  // The eye's direction from the framing centre in SoftRas's angles (render/camera.h, look_at_camera:
  // eye − c = d·(cos e·sin a, sin e, −cos e·cos a)), degrees. In the canonical frame (mesh/canonical_frame.h:
  // x width, y height with the ground at +y, z length, front +z): elevation 90 looks from below (the
  // ground side), −90 from the top (azimuth 0 there); azimuth 0 from behind (−z), 180 from the front, ±90
  // from the sides (±x). Azimuth in (−180, 180].
  double azimuth_deg = 0;
  double elevation_deg = 0;
  double iou = 0;                   // both / union
  double false_positive_share = 0;  // pixels of the converted mesh only / union: the mesh too fat there
  double false_negative_share = 0;  // pixels of the CAD only / union: parts of the CAD missing
  long union_pixels = 0;            // pixels covered by either mesh (iou + both shares = 1)
};

// One record per camera: cameras and overlaps of the same length and order, overlap's `a` the converted
// mesh and `b` the CAD (as evaluate_conversion passes them to silhouette_overlaps), `centre` the point the
// cameras look at. Throws shape::Error when the lengths differ, a view covers no pixel, or an eye is at the
// centre.
std::vector<ViewIoU> view_ious(const std::vector<Camera>& cameras, const Eigen::Vector3d& centre,
                               const std::vector<SilhouetteOverlap>& overlaps);

}  // namespace shape
