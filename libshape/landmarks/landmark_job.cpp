#include "libshape/landmarks/landmark_job.h"

#include <cmath>
#include <limits>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/car_models.h"
#include "libshape/landmarks/car_meshes.h"
#include "libshape/landmarks/image_split.h"
#include "libshape/landmarks/kpts_mapping.h"
#include "libshape/pipeline/validate_bundle.h"

namespace shape {

namespace {

std::set<int> model_ids(const std::vector<CarAnnotation>& cars) {
  std::set<int> ids;
  for (const auto& c : cars) ids.insert(c.model_id);
  return ids;
}

}  // namespace

LandmarkJobResult run_landmark_job(const LandmarkJob& job) {
  if (job.split != "all" && job.split != "a" && job.split != "b")
    throw Error("split must be all, a or b (got '" + job.split + "')");
  const std::vector<CarModel> models = read_car_models(job.models);
  const Intrinsics K = read_camera_intrinsics(job.intrinsics);
  KeypointAnnotations ann = read_keypoint_annotations(job.annotations, models, K);
  LandmarkJobResult r;
  r.issues = ann.issues;
  r.cars_read = static_cast<int>(ann.cars.size() + ann.issues.total());

  const CarMeshes meshes = load_car_meshes(job.meshes, models, model_ids(ann.cars), job.scale);
  std::vector<CarAnnotation> drawable = select_drawable_cars(ann.cars, meshes, job.meshes, r.issues);

  std::optional<CarMeshes> ref_meshes;
  std::vector<std::vector<LandmarkCandidate>> ref_table;
  if (!job.reference.empty()) {
    ref_table = read_kpts_mapping(job.reference);
    if (!job.reference_meshes.empty()) {
      const double s = job.reference_scale > 0 ? job.reference_scale : job.scale;
      ref_meshes = load_car_meshes(job.reference_meshes, models, model_ids(drawable), s);
      InputIssues ref_issues;
      drawable = select_drawable_cars(drawable, *ref_meshes, job.reference_meshes, ref_issues);
      for (const auto& m : ref_issues.messages) r.issues.add("reference: unusable car", m);
    }
  }

  std::vector<CarAnnotation> voting, measured;
  for (const auto& car : drawable) {
    const bool in_a = image_split_part(car.image_id) == 0;
    if (job.split == "all" || in_a == (job.split == "a"))
      voting.push_back(car);
    else
      measured.push_back(car);
  }
  if (voting.empty())
    throw Error("no usable annotated car to vote with (" + std::to_string(r.issues.total()) + " skipped)");
  if (job.split != "all" && measured.empty()) throw Error("no usable annotated car in the held-out part");
  r.robust = robust_vote(meshes, voting, K, job.vote, job.robust);
  r.vote = std::move(r.robust.vote);
  r.robust.vote = {};
  voting = r.robust.kept;
  r.cars_voting = static_cast<int>(voting.size());
  r.cars_measured = static_cast<int>(job.split == "all" ? voting.size() : measured.size());

  r.landmarks = landmark_vertices(r.vote);
  r.kpts_mapping_file = job.out / "kpts_mapping" / "kpts_mapping.npy";
  write_kpts_mapping(r.kpts_mapping_file, r.vote, job.vote.top);

  r.in_sample = landmark_reprojection_error(r.landmarks, meshes, voting, K);
  r.correspondence = correspondence_spread(meshes, voting, K, job.vote, r.landmarks);
  const std::vector<CarAnnotation>& eval_cars = job.split == "all" ? voting : measured;
  if (job.split != "all") r.held_out = landmark_reprojection_error(r.landmarks, meshes, measured, K);
  if (!ref_table.empty())
    r.reference = landmark_reprojection_error(kpts_mapping_landmarks(ref_table),
                                              ref_meshes ? *ref_meshes : meshes, eval_cars, K);

  if (job.surface.enabled) {
    r.surface = fit_surface_points(meshes, voting, K, r.landmarks, job.surface);
    const LandmarkMap L = surface_landmark_map(r.surface->points, meshes.vertex_count);
    r.surface_in_sample = landmark_reprojection_error(L, meshes, voting, K);
    if (job.split != "all") r.surface_held_out = landmark_reprojection_error(L, meshes, measured, K);
    const Eigen::MatrixXi& F = meshes.by_model.begin()->second.F;
    const SurfacePointsRecord points{
        "per keypoint k, its landmark on a mesh V of the template's topology is Σ_c weights[c] · "
        "V[vertices[c]] (face `face`, barycentric weights; the same on every mesh), fitted on the annotated "
        "cars the landmark table was voted on (libshape/landmarks/surface_points.h); face −1: no landmark",
        meshes.vertex_count,
        static_cast<int>(F.rows()),
        faces_sha256(F),
        job.surface,
        r.landmarks,
        r.surface->points};
    r.surface_points_file = job.out / "kpts_mapping" / "surface_points.json";
    write_text_atomically(r.surface_points_file, nlohmann::json(points).dump(2) + "\n");
  }

  std::map<int, std::vector<int>> by_vertex;
  for (int k = 0; k < kNumCarKeypoints; ++k)
    if (r.landmarks[k] >= 0) by_vertex[r.landmarks[k]].push_back(k);
  for (const auto& [vertex, ks] : by_vertex)
    if (ks.size() > 1) r.shared_vertices.push_back(ks);

  LandmarksRecord& rec = r.record;
  rec.settings = {job.vote,
                  job.robust,
                  job.surface,
                  job.split,
                  "image part = SplitMix64(image_id) & 1; a = 0, b = 1",
                  job.meshes.string(),
                  job.annotations.string(),
                  job.reference.string(),
                  job.scale};
  const auto behind = r.issues.counts.find("behind the camera");
  rec.rejected = {r.robust.median_relative_error, static_cast<int>(r.robust.rejected.size()), r.robust.counts,
                  behind == r.issues.counts.end() ? 0 : behind->second, r.robust.rejected};
  rec.correspondence = {
      "per keypoint and car model: distance on the model's mesh between the vertex its own "
      "annotations vote for and the set's landmark (landmarks/correspondence.h)",
      r.correspondence.min_votes,
      r.correspondence.pairs,
      r.correspondence.mean_mm_all,
      r.correspondence.median_mm_all,
      r.correspondence.agreement};
  rec.cars = {r.cars_read, r.cars_voting, r.cars_measured, r.issues.counts};
  rec.vertices = {r.vote.vertices_projected, r.vote.vertices_visible};
  rec.error = {r.in_sample, r.held_out, r.reference, r.surface_in_sample, r.surface_held_out};
  rec.shared_vertices = r.shared_vertices;
  for (int k = 0; k < kNumCarKeypoints; ++k) {
    const KeypointVote& kv = r.vote.keypoints[k];
    LandmarkKeypoint e;
    e.keypoint = k;
    e.vertex = kv.landmark();
    e.votes = kv.candidates.empty() ? 0 : kv.candidates[0].votes;
    e.margin = kv.margin();
    if (kv.candidates.size() > 1)
      e.runner_up = LandmarkRunnerUp{kv.candidates[1].vertex, kv.candidates[1].votes};
    e.cars_labelled = kv.cars_labelled;
    e.cars_voting = kv.cars_voting;
    e.mean_reprojection_px = r.in_sample.keypoint_mean_px[k];
    e.held_out_mean_reprojection_px =
        r.held_out ? r.held_out->keypoint_mean_px[k] : std::numeric_limits<double>::quiet_NaN();
    for (int other : by_vertex[kv.landmark()])
      if (other != k && kv.landmark() >= 0) e.shares_vertex_with.push_back(other);
    e.correspondence_mean_mm = r.correspondence.mean_mm[k];
    e.correspondence_median_mm = r.correspondence.median_mm[k];
    e.correspondence_models = r.correspondence.models[k];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    e.surface_cost_px = r.surface ? r.surface->cost_px[k] : nan;
    e.vertex_cost_px = r.surface ? r.surface->vertex_cost_px[k] : nan;
    e.surface_held_out_mean_reprojection_px =
        r.surface_held_out ? r.surface_held_out->keypoint_mean_px[k] : nan;
    if (r.surface && r.surface->points[k].face >= 0) e.surface_point = r.surface->points[k];
    rec.keypoints.push_back(std::move(e));
  }
  for (size_t i = 0; i < r.issues.messages.size() && i < 50; ++i)
    rec.warnings.push_back(r.issues.messages[i]);
  r.landmarks_json_file = job.out / "landmarks.json";
  write_text_atomically(r.landmarks_json_file, nlohmann::json(rec).dump(2) + "\n");
  return r;
}

}  // namespace shape
