#pragma once
// JSON records of the evaluation: its options (EvalOptions), one car's figures (ShapeEval) and one view's
// (ViewIoU, `shapekit eval --per-view`), as
// `shapekit eval --json` and `shapekit build`'s manifest and cache keys write them and every reader reads
// them. Keys are the field names; a count that was not made (std::optional) is null.
// from_json throws nlohmann's exceptions on a missing key or a wrong type.
#include <nlohmann/json.hpp>

#include "libshape/core/json_util.h"
#include "libshape/eval/evaluate_conversion.h"

namespace shape {

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(EvalOptions, views, resolution, camera_distance, viewing_angle_deg, phase,
                                   visibility_views, visibility_resolution, depth_tolerance, mesh_samples,
                                   cad_candidates, seed)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ShapeEval, iou, iou_min, accuracy, completeness, chamfer, hausdorff95,
                                   mesh_samples, cad_outer_samples, cad_area, cad_outer_area,
                                   self_intersections, flipped_faces, seconds)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ViewIoU, view, azimuth_deg, elevation_deg, iou, false_positive_share,
                                   false_negative_share, union_pixels)

}  // namespace shape
