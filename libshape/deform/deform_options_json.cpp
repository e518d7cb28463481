#include "libshape/deform/deform_options_json.h"

namespace shape {

nlohmann::json deform_options_to_json(const DeformOptions& o) {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : o.stages)
    stages.push_back({{"resolution", s.resolution}, {"sigma", s.sigma}, {"iterations", s.iterations}});
  nlohmann::json angles = nlohmann::json::array();
  for (const auto& a : o.camera_angles) angles.push_back({a.x(), a.y(), a.z()});
  return {{"views", o.views},
          {"camera_angles", angles},
          {"views_per_iteration", o.views_per_iteration},
          {"camera_distance", o.camera_distance},
          {"viewing_angle_deg", o.viewing_angle_deg},
          {"view_phase", o.view_phase},
          {"stages", stages},
          {"laplacian_weight", o.laplacian_weight},
          {"flatten_weight", o.flatten_weight},
          {"surface_weight", o.surface_weight},
          {"surface_epsilon", o.surface_epsilon},
          {"surface_views", o.surface_views},
          {"surface_resolution", o.surface_resolution},
          {"repeat_below_iou", o.repeat_below_iou},
          {"repeat_min_gain", o.repeat_min_gain},
          {"max_stage_repeats", o.max_stage_repeats},
          {"lr", o.lr},
          {"beta1", o.beta1},
          {"beta2", o.beta2},
          {"stage_end_lr", o.stage_end_lr},
          {"init", o.init == DeformInit::Template            ? "template"
                   : o.init == DeformInit::BoundingEllipsoid ? "bounding_ellipsoid"
                                                             : "shrink_wrap"},
          {"shrink_wrap",
           {{"iterations", o.shrink_wrap.iterations},
            {"step", o.shrink_wrap.step},
            {"relax", o.shrink_wrap.relax}}},
          {"init_fill", o.init_fill},
          {"cull_eps", o.cull_eps},
          {"seed", o.seed},
          {"symmetry", o.symmetry}};
}

}  // namespace shape
