#pragma once
// `shapekit build`: CAD set → shape bundle in one resumable run.
//
//   convert     each car's CAD prepared (mesh/prepare_cad.h: clean-up, canonical frame, decimation) and
//               deformed to the template (deform/deform_to_template.h) → converted/NAME.obj, canonical frame
//   evaluate    each conversion against its CAD under the same frame (eval/evaluate_conversion.h); with a GSNet release given,
//               GSNet's mesh of the same car as well (evaluate_gsnet)
//   cluster     k-means over the converted meshes (cluster/clustering.h) → clusters.json
//   pca         per-cluster PCA and the bundle's means and bases (pca/shape_space.h) → merge_mean_car_shape/,
//               pca_components/, basis.json
//   landmarks   the 66-keypoint vote (landmarks/landmark_job.h) → kpts_mapping/, landmarks.json, and the
//               table's names, flip pairs and confidence (landmarks/keypoint_semantics.h) → keypoints.json;
//               or, with landmarks_from, another bundle's table transferred (landmarks/transfer_landmarks.h),
//               with its kpts_mapping/surface_points.json copied exactly where it has one;
//               or, with keypoints3d, the vertices nearest given 3D keypoints (landmarks/keypoints3d.h)
//   (template)  the template's left/right vertex map (template/mirror_record.h) → mirror.npy
//   manifest    manifest.json: inputs with content hashes, every parameter, tool version, template hash,
//               per-car metrics (IoU, surface distances, cluster, LOO error), per-cluster figures, landmark
//               figures (errors, per-keypoint vote margins), timings, the hash of every bundle file, and
//               whether runtime/shape_basis.h loads the bundle (with the reason when it does not)
//
// Every step, and every car of the per-car steps, is cached under a key hashed from its inputs' content and
// its parameters (pipeline/step_cache.h): a rerun skips finished work, a run killed at any point resumes
// where it stopped, and no file that looks complete is ever half-written (all writes are atomic, stamps come
// last). One build at a time may write a bundle (a lock under steps/).
//
// Cars are converted and evaluated `threads` at a time, each car on one thread (its views serial), as
// `shapekit deform` does; results do not depend on the thread count.
//
// Failure containment: a car whose conversion or evaluation fails is recorded in the manifest with status
// "failed" and its error, and is not cached (a rerun retries it). Unless allow_failures is set, the build
// then stops (after writing the manifest) with an error naming the car; with it, the bundle is built from
// the other cars.
//
// Scale-out: with shard_count = n > 1 the run converts and evaluates only the cars whose index in
// car_models.csv is ≡ shard_index (mod n) and stops (manifest.json then says "complete": false). A run with
// from_shards imports every finished car whose key matches from those bundles, computes what is missing, and
// goes on to the end; with import_only it computes no car itself and records a car no shard finished as
// failed, with the error its shard recorded (workflow/Snakefile gathers its one-car shards so). A shard's
// manifest tells which cars to look for in it, so gathering n one-car shards costs O(n), not O(n²).
// until = "cluster" or "pca" stops after that step without writing manifest.json (unless a car failed and
// failures are not allowed), so that a workflow engine can run the whole-set steps as separate jobs on one
// bundle, the last of which writes the manifest.
#include <filesystem>
#include <string>
#include <vector>

#include "libshape/cluster/clustering.h"
#include "libshape/deform/deform_to_template.h"
#include "libshape/eval/evaluate_conversion.h"
#include "libshape/landmarks/robust_vote.h"
#include "libshape/landmarks/surface_points.h"
#include "libshape/landmarks/vote_landmarks.h"
#include "libshape/mesh/prepare_cad.h"
#include "libshape/pca/pca.h"
#include "libshape/pipeline/progress_log.h"
#include "libshape/pipeline/records.h"

namespace shape {

struct BuildOptions {
  std::filesystem::path cad_dir, models, annotations,
      intrinsics;  // annotations, intrinsics: unused by shards
  std::filesystem::path out;
  std::filesystem::path template_path;  // empty: the default template
  PrepareOptions prepare;               // clean-up, canonical frame, decimation before the conversion
  DeformOptions deform;
  EvalOptions eval;
  ClusterOptions cluster;
  PcaOptions pca;
  VoteOptions vote;
  RobustVoteOptions robust;     // which annotations the vote sets aside (landmarks/robust_vote.h)
  SurfacePointOptions surface;  // the voted landmarks' surface points (landmarks/surface_points.h)
  std::string landmark_split = "all";
  // With landmarks_from (a bundle of the same template topology): its landmark table carried over with a
  // confidence per landmark (landmarks/transfer_landmarks.h) instead of the vote, and its surface points
  // copied byte for byte when it has them; annotations and intrinsics are then not needed.
  std::filesystem::path landmarks_from;
  // With keypoints3d (a file of 66 3D points per CAD model, landmarks/keypoints3d.h): the landmark table
  // selected from those points instead of the vote. Exclusive with landmarks_from and with annotations and
  // intrinsics.
  std::filesystem::path keypoints3d;
  std::filesystem::path gsnet;  // optional GSNet release folder to compare with (evaluation and landmarks)
  int shard_index = 0, shard_count = 1;
  std::vector<std::filesystem::path> from_shards;
  bool import_only = false;  // with from_shards: convert and evaluate nothing here
  // A shard run that computes nothing and records every car of its slice as failed with this reason: what a
  // job runner writes when the shard's own run was killed (a timeout, a crash), so the failure is recorded.
  std::string mark_failed;
  std::string until;            // "" (every step), "cluster" or "pca": the last step to run
  int threads = 2;              // cars at a time, >= 1
  bool allow_failures = false;  // build the bundle from the cars that did not fail
};

struct BuildSummary {
  Manifest manifest;      // what manifest.json holds
  RunCounts run;          // = manifest.run
  bool complete = false;  // false for a shard run
};

// Checks every option and input before any work: shard i/n, shards combined with from_shards, the frame
// options (mesh/canonical_frame.h, check_frame_options), the face budget and hole size, the input files and
// folders (annotations and intrinsics for a full build without landmarks_from or keypoints3d, the
// landmarks_from bundle, the keypoints3d file read in full and its models checked against car_models.csv
// (read_keypoints3d, check_keypoints3d_models), shard bundles, the GSNet folder), that at most one landmark
// source is given (annotations or intrinsics, landmarks_from, keypoints3d), the landmark split (all, a or
// b), import_only without from_shards, mark_failed without a shard, until (empty, cluster or pca; not with a
// shard), the options of every step (deform, evaluation, clustering with k no more than the cars, PCA, vote,
// robust vote), threads, and that `out` can be created and written. Throws shape::Error naming the option
// or file.
void validate_build_options(const BuildOptions& options);

// Runs the build. Throws shape::Error on bad options (validate_build_options), on a CAD model listed in
// car_models.csv without a CAD file in cad_dir, on a failed car unless allow_failures (naming the car and
// its error; a CAD model that cannot be prepared, mesh/prepare_cad.h, is a failed car), and on any
// whole-set step's error. What finished before the error stays cached.
BuildSummary build_bundle(const BuildOptions& options, ProgressLog& log);

// The cache key of one car's conversion: its CAD content, the template, the tool version and every
// PrepareOptions and DeformOptions field (through their JSON records, mesh/prepare_cad.h and
// deform/deform_options_json.h).
std::string conversion_key(const std::string& cad_sha256, const std::string& template_sha256,
                           const PrepareOptions& prepare, const DeformOptions& options);

// Named presets of the evaluation (the demo on the synthetic set uses "quick"): "quick", "default".
// Conversion schedules: deform/deform_preset.h. Throws shape::Error naming the text when it is neither.
EvalOptions eval_preset(const std::string& text);

}  // namespace shape
