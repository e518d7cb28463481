#pragma once
// JSON records of the landmark step: the vote's options (VoteOptions), a reprojection error (LandmarkError),
// and the step's whole result (LandmarksRecord), which is landmarks.json and, unchanged, the "landmarks"
// entry of `shapekit build`'s manifest. Keys are the field names. A per-keypoint error that was not
// measured (NaN) is null; an optional part (held_out, reference, runner_up) is null where absent.
// from_json throws nlohmann's exceptions on a missing key or a wrong type, shape::Error on an unknown vote
// direction.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "libshape/core/json_util.h"
#include "libshape/landmarks/landmark_error.h"
#include "libshape/landmarks/robust_vote.h"
#include "libshape/landmarks/surface_points.h"
#include "libshape/landmarks/vote_landmarks.h"

namespace shape {

SHAPE_JSON_ENUM(VoteDirection, {{VoteDirection::KeypointToVertex, "keypoint_to_vertex"},
                                {VoteDirection::VertexToKeypoint, "vertex_to_keypoint"}})

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(VoteOptions, direction, visibility, depth_tolerance, top)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RobustVoteOptions, enabled, max_tilt_deg, reprojection_factor)

void to_json(nlohmann::json& j, const LandmarkError& e);
void from_json(const nlohmann::json& j, LandmarkError& e);

// What the step was asked to do.
struct LandmarkSettings {
  VoteOptions vote;
  RobustVoteOptions robust;
  SurfacePointOptions surface;
  std::string split = "all";                   // "all", "a" or "b" (landmark_job.h)
  std::string split_rule;                      // how an image is assigned to part a or b, in words
  std::string meshes, annotations, reference;  // paths as given; reference empty when none
  double scale = 1.0;                          // of the meshes
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkSettings, vote, robust, surface, split, split_rule, meshes,
                                   annotations, reference, scale)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RejectedCar, annotation_id, reason, value)

// The annotations the robust vote set aside (landmarks/robust_vote.h), and the cars skipped because a
// keypoint lies behind the camera (counted with the other skipped inputs, repeated here).
struct LandmarkRejections {
  double median_relative_error = 0;  // of the first vote, over the cars that passed the tilt test
  int total = 0;
  std::map<std::string, int> counts;  // reason → cars
  int behind_the_camera = 0;
  std::vector<RejectedCar> cars;  // in input order within each pass
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkRejections, median_relative_error, total, counts,
                                   behind_the_camera, cars)

// How consistently the landmarks sit on the same part of every model (landmarks/correspondence.h).
struct LandmarkCorrespondence {
  std::string measure;  // in words
  int min_votes = 2;
  long long pairs = 0;                // (keypoint, model) pairs measured
  double mean_mm = 0, median_mm = 0;  // over those pairs; NaN (null) where there is none
  double agreement = 0;               // fraction of the pairs whose own vertex is the landmark
};
void to_json(nlohmann::json& j, const LandmarkCorrespondence& c);
void from_json(const nlohmann::json& j, LandmarkCorrespondence& c);

struct LandmarkCarCounts {
  int read = 0, voting = 0, measured = 0;
  std::map<std::string, int> skipped;  // reason → cars
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkCarCounts, read, voting, measured, skipped)

struct LandmarkVertexCounts {
  long long projected = 0, visible = 0;  // over all voting cars
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkVertexCounts, projected, visible)

struct LandmarkErrors {
  LandmarkError in_sample;                 // our landmarks on the voting cars
  std::optional<LandmarkError> held_out;   // on the other part (split a or b)
  std::optional<LandmarkError> reference;  // the reference table on the cars ours is measured on
  // Our surface points (surface_points.h) in place of the vertices, on the same cars; null when not fitted.
  std::optional<LandmarkError> surface_in_sample, surface_held_out;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkErrors, in_sample, held_out, reference, surface_in_sample,
                                   surface_held_out)

struct LandmarkRunnerUp {
  int vertex = -1;
  long long votes = 0;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkRunnerUp, vertex, votes)

struct LandmarkKeypoint {
  int keypoint = 0;
  int vertex = -1;  // the landmark; −1 where the keypoint got no vote
  long long votes = 0, margin = 0;
  std::optional<LandmarkRunnerUp> runner_up;
  int cars_labelled = 0, cars_voting = 0;
  double mean_reprojection_px = 0;           // in sample; NaN where no car labelled it
  double held_out_mean_reprojection_px = 0;  // NaN without a held-out part or where none labelled it
  std::vector<int> shares_vertex_with;       // other keypoints with the same landmark vertex
  double correspondence_mean_mm = 0;         // LandmarkCorrespondence per keypoint; NaN where no model
  double correspondence_median_mm = 0;       // qualified
  int correspondence_models = 0;
  std::optional<SurfacePoint> surface_point;  // the refined landmark; null when not fitted
  double surface_cost_px = 0;  // its fit cost on the voting cars (surface_points.h); NaN where none
  double vertex_cost_px = 0;   // the vertex's, the same measure
  double surface_held_out_mean_reprojection_px = 0;  // NaN without a held-out part or a surface point
};
void to_json(nlohmann::json& j, const LandmarkKeypoint& k);
void from_json(const nlohmann::json& j, LandmarkKeypoint& k);

struct LandmarksRecord {
  LandmarkSettings settings;
  LandmarkRejections rejected;
  LandmarkCorrespondence correspondence;
  LandmarkCarCounts cars;
  LandmarkVertexCounts vertices;
  LandmarkErrors error;
  std::vector<std::vector<int>> shared_vertices;  // groups of keypoints whose landmark is one vertex
  std::vector<LandmarkKeypoint> keypoints;        // kNumCarKeypoints entries, in keypoint order
  std::vector<std::string> warnings;              // the first 50 skipped inputs, in words
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarksRecord, settings, rejected, correspondence, cars, vertices, error,
                                   shared_vertices, keypoints, warnings)

// kpts_mapping/surface_points.json: each keypoint's landmark as a point on the template surface, read by the
// runtime (ShapeBasis, LandmarkKind::SurfacePoint). The landmark table (kpts_mapping.npy) is unchanged:
// `landmark_vertices` repeats its [:, 0, 0] so that a bundle whose table and points disagree is refused.
struct SurfacePointsRecord {
  std::string meaning;                   // in words
  int vertex_count = 0, face_count = 0;  // of the template the points are on
  std::string faces_sha256;              // of that template's faces (as the manifest's template hash)
  SurfacePointOptions options;
  std::vector<int> landmark_vertices;  // kNumCarKeypoints: the voted vertex each point was refined from
  std::vector<SurfacePoint> points;    // kNumCarKeypoints
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SurfacePointsRecord, meaning, vertex_count, face_count, faces_sha256,
                                   options, landmark_vertices, points)

}  // namespace shape
