#include "libshape/landmarks/landmarks_record.h"

namespace shape {

void to_json(nlohmann::json& j, const LandmarkError& e) {
  j = {{"cars", e.cars},
       {"count", e.count},
       {"median_px", e.median_px},
       {"mean_px", e.mean_px},
       {"within_5pct", e.within_5pct},
       {"keypoint_mean_px", numbers_or_null(e.keypoint_mean_px)},
       {"keypoint_count", e.keypoint_count}};
}

void from_json(const nlohmann::json& j, LandmarkError& e) {
  j.at("cars").get_to(e.cars);
  j.at("count").get_to(e.count);
  j.at("median_px").get_to(e.median_px);
  j.at("mean_px").get_to(e.mean_px);
  j.at("within_5pct").get_to(e.within_5pct);
  e.keypoint_mean_px = numbers_or_nan(j.at("keypoint_mean_px"));
  j.at("keypoint_count").get_to(e.keypoint_count);
}

void to_json(nlohmann::json& j, const LandmarkKeypoint& k) {
  j = {{"keypoint", k.keypoint},
       {"vertex", k.vertex},
       {"votes", k.votes},
       {"margin", k.margin},
       {"runner_up", k.runner_up},
       {"cars_labelled", k.cars_labelled},
       {"cars_voting", k.cars_voting},
       {"mean_reprojection_px", number_or_null(k.mean_reprojection_px)},
       {"held_out_mean_reprojection_px", number_or_null(k.held_out_mean_reprojection_px)},
       {"shares_vertex_with", k.shares_vertex_with},
       {"correspondence_mean_mm", number_or_null(k.correspondence_mean_mm)},
       {"correspondence_median_mm", number_or_null(k.correspondence_median_mm)},
       {"correspondence_models", k.correspondence_models},
       {"surface_point", k.surface_point},
       {"surface_cost_px", number_or_null(k.surface_cost_px)},
       {"vertex_cost_px", number_or_null(k.vertex_cost_px)},
       {"surface_held_out_mean_reprojection_px", number_or_null(k.surface_held_out_mean_reprojection_px)}};
}

void from_json(const nlohmann::json& j, LandmarkKeypoint& k) {
  j.at("keypoint").get_to(k.keypoint);
  j.at("vertex").get_to(k.vertex);
  j.at("votes").get_to(k.votes);
  j.at("margin").get_to(k.margin);
  j.at("runner_up").get_to(k.runner_up);
  j.at("cars_labelled").get_to(k.cars_labelled);
  j.at("cars_voting").get_to(k.cars_voting);
  k.mean_reprojection_px = number_or_nan(j.at("mean_reprojection_px"));
  k.held_out_mean_reprojection_px = number_or_nan(j.at("held_out_mean_reprojection_px"));
  j.at("shares_vertex_with").get_to(k.shares_vertex_with);
  k.correspondence_mean_mm = number_or_nan(j.at("correspondence_mean_mm"));
  k.correspondence_median_mm = number_or_nan(j.at("correspondence_median_mm"));
  j.at("correspondence_models").get_to(k.correspondence_models);
  j.at("surface_point").get_to(k.surface_point);
  k.surface_cost_px = number_or_nan(j.at("surface_cost_px"));
  k.vertex_cost_px = number_or_nan(j.at("vertex_cost_px"));
  k.surface_held_out_mean_reprojection_px = number_or_nan(j.at("surface_held_out_mean_reprojection_px"));
}

void to_json(nlohmann::json& j, const LandmarkCorrespondence& c) {
  j = {{"measure", c.measure},
       {"min_votes", c.min_votes},
       {"pairs", c.pairs},
       {"mean_mm", number_or_null(c.mean_mm)},
       {"median_mm", number_or_null(c.median_mm)},
       {"agreement", c.agreement}};
}

void from_json(const nlohmann::json& j, LandmarkCorrespondence& c) {
  j.at("measure").get_to(c.measure);
  j.at("min_votes").get_to(c.min_votes);
  j.at("pairs").get_to(c.pairs);
  c.mean_mm = number_or_nan(j.at("mean_mm"));
  c.median_mm = number_or_nan(j.at("median_mm"));
  j.at("agreement").get_to(c.agreement);
}

}  // namespace shape
