#pragma once
// The JSON record of a conversion's parameters (DeformOptions, its stages and init): what `shapekit deform`
// writes beside each mesh, what `shapekit build` records in its manifest, and what its conversion cache key
// hashes (pipeline/build_steps.h, conversion_key). Keys are the field names. The field list below is the
// only one: a field of DeformOptions left out of it would let a changed option reuse conversions made
// without it, so a new field goes here in the same change (tests/test_records.cpp perturbs every field this
// list writes and checks that the key changes).
// from_json throws nlohmann's exceptions on a missing key or a wrong type, shape::Error on an unknown init or
// mirror_plane.
#include <nlohmann/json.hpp>

#include "libshape/core/json_util.h"
#include "libshape/deform/deform_to_template.h"

namespace shape {

SHAPE_JSON_ENUM(DeformInit, {{DeformInit::Template, "template"},
                             {DeformInit::BoundingEllipsoid, "bounding_ellipsoid"},
                             {DeformInit::ShrinkWrap, "shrink_wrap"},
                             {DeformInit::Shape, "shape"}})

SHAPE_JSON_ENUM(MirrorPlane, {{MirrorPlane::Search, "search"}, {MirrorPlane::Box, "box"}})

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(DeformStage, resolution, sigma, iterations)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ShrinkWrapOptions, iterations, step, relax)

// The initial shape is recorded by its file and the file's SHA-256 (the key of a conversion changes with
// the content); from_json leaves V empty: a reader that re-runs a conversion reads the file again.
inline void to_json(nlohmann::json& j, const InitShape& s) { j = {{"file", s.file}, {"sha256", s.sha256}}; }
inline void from_json(const nlohmann::json& j, InitShape& s) {
  j.at("file").get_to(s.file);
  j.at("sha256").get_to(s.sha256);
  s.V.resize(0, 3);
}

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(DeformOptions, views, camera_angles, views_per_iteration, camera_distance,
                                   viewing_angle_deg, view_phase, stages, laplacian_weight, flatten_weight,
                                   surface_weight, surface_epsilon, surface_views, surface_resolution,
                                   surface_half_queries, surface_query_interval, completeness_weight,
                                   completeness_samples, completeness_stages, completeness_query_interval,
                                   completeness_inside_weight, orientation_weight, orientation_margin,
                                   orientation_repair_rounds, orientation_repair_steps, repeat_below_iou,
                                   repeat_min_gain, max_stage_repeats, thin_laplacian_weight,
                                   thin_flatten_weight, thin_stages, thin_views, thin_camera_distance,
                                   thin_viewing_angle_deg, thin_restarts, thin_polish_steps, thin_polish_lr,
                                   thin_repair_rings, untangle_rounds, plateau_window, plateau_min_gain, lr,
                                   beta1, beta2, stage_end_lr, init, shrink_wrap, init_shape, init_fill,
                                   cull_eps, seed, symmetry, symmetry_min_cad_mirror_iou, mirror_plane)

}  // namespace shape
