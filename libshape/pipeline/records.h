#pragma once
// Typed records of the pipeline's results, each with one to_json/from_json that every writer and reader
// uses (docs/pipeline.md, "Records"):
//   ConversionRecord   one car's conversion: `shapekit deform`'s NAME.json beside each mesh, the convert
//                      step's cache record and the manifest's cars[].conversion, all one form
//   CarRecord          one car's row of the manifest (inputs, status, conversion, evaluations, cluster, LOO)
//   ClusterSummary,    the pca step's figures: per cluster (size, members, components, variances, mean LOO
//   PcaRecord          error) and per car (CarLoo)
//   Manifest           manifest.json as a whole; its "landmarks" is landmarks.json's LandmarksRecord
// The records of the steps' options live beside the options (deform/deform_options_json.h,
// eval/eval_json.h, cluster/cluster_options_json.h, pca/pca_options_json.h, landmarks/landmarks_record.h),
// shared conventions (null for absent or not finite) in core/json_util.h.
// Every from_json throws nlohmann's exceptions on a missing key or a wrong type and shape::Error on a bad
// enum name; read_manifest names the file.
#include <array>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "libshape/cluster/cluster_options_json.h"
#include "libshape/core/json_util.h"
#include "libshape/deform/deform_options_json.h"
#include "libshape/deform/untangle.h"
#include "libshape/eval/eval_json.h"
#include "libshape/landmarks/keypoint_semantics.h"
#include "libshape/landmarks/keypoints3d.h"
#include "libshape/landmarks/landmarks_record.h"
#include "libshape/mesh/prepare_cad.h"
#include "libshape/pca/pca_options_json.h"
#include "libshape/template/mirror_record.h"

namespace shape {

struct ConversionNormalization {
  std::array<double, 3> center{};  // normalized = (cad − center) · scale
  double scale = 1;
  std::string note;  // the formula in words, for readers of the file
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ConversionNormalization, center, scale, note)

struct ConversionLosses {
  double neg_iou = 0, laplacian = 0, flatten = 0, surface = 0, total = 0;  // at the last step
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ConversionLosses, neg_iou, laplacian, flatten, surface, total)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(UntangleResult, self_intersections_before, flipped_before,
                                   self_intersections, flipped, rounds, stalls, faces, moved_vertices,
                                   max_displacement)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(DeformRun, seed, train_iou, thin_parts, kept)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CleanDescentResult, steps, undone, loss_before, loss_after)

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LocalRepairResult, rounds, steps, moved_vertices, flipped_before,
                                   self_intersections_before, flipped, self_intersections, max_displacement)

struct ConversionQuality {
  double train_iou = 0;  // DeformResult::train_iou
  bool closed = false;
  std::optional<long> genus;  // absent where mesh_info cannot tell (not a manifold)
  int flipped_faces = 0;      // against the template (eval/mesh_quality.h)
  int self_intersections = 0;
  double cad_mirror_iou = -1;     // DeformResult::cad_mirror_iou (−1: no symmetric run)
  int flipped_before_repair = 0;  // DeformResult::flipped_before_repair
  int repair_steps = 0;           // DeformResult::repair_steps
  // DeformResult::local_repair: the thin parts' local orientation repair (deform/local_repair.h),
  // max_displacement in metres; all zeros when none ran (the global repair or none).
  LocalRepairResult local_repair;
  // DeformResult::mirror_plane: the plane mirrored about, the box centre and the CAD's asymmetry figures
  // (mesh/sagittal_plane.h); null when the conversion was not symmetric.
  std::optional<SagittalPlane> mirror_plane;
  // DeformResult::untangle: the final repair (deform/untangle.h), what it found and did, max_displacement
  // in metres; its self_intersections and flipped are what it left, counted where it ran (the normalized
  // frame), flipped_faces and self_intersections above those of the mesh as written.
  UntangleResult final_repair;
  // DeformResult::polish: the thin parts' clean descent after the final repair (deform/clean_descent.h),
  // all zeros when none ran.
  CleanDescentResult clean_descent;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ConversionQuality, train_iou, closed, genus, flipped_faces,
                                   self_intersections, cad_mirror_iou, flipped_before_repair, repair_steps,
                                   local_repair, mirror_plane, final_repair, clean_descent)

struct ConversionRecord {
  std::string input;           // the CAD file
  std::string output;          // the mesh written: a path (deform), or relative to the bundle (build)
  PrepareOptions prepare;      // how the CAD was prepared (mesh/prepare_cad.h) ...
  CadPreparation preparation;  // ... and what that did: the frame the mesh is in, clean-up, decimation
  DeformOptions parameters;
  ConversionNormalization normalization;
  ConversionLosses losses;
  int surface_faces = 0, iterations = 0;
  std::vector<double> stage_iou;  // DeformResult::stage_iou
  std::vector<int> stage_steps;   // DeformResult::stage_steps
  bool thin_parts = false;        // DeformResult::thin_parts (thin-part regularizer weights were used)
  std::vector<DeformRun> runs;    // DeformResult::runs (the thin-part restarts; empty: one run)
  bool symmetry_dropped = false;  // DeformResult::symmetry_dropped (converted again without symmetry)
  double seconds = 0, cpu_seconds = 0;
  ConversionQuality quality;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ConversionRecord, input, output, prepare, preparation, parameters,
                                   normalization, losses, surface_faces, iterations, stage_iou, stage_steps,
                                   thin_parts, runs, symmetry_dropped, seconds, cpu_seconds, quality)

// The record of one conversion of `input`, prepared with `prepare` (which did `preparation`) and deformed
// with `options`, whose mesh went to `output`: the result's figures and the quality of its mesh (mesh_info,
// count_flipped_faces against templV, count_self_intersections).
ConversionRecord make_conversion_record(const std::string& input, const std::string& output,
                                        const PrepareOptions& prepare, const CadPreparation& preparation,
                                        const DeformOptions& options, const DeformResult& result,
                                        const Eigen::MatrixXd& templV);

// Leave-one-out reconstruction errors of one car (pca/leave_one_out.h), millimetres; NaN (null) where the
// car could not be left out (a cluster of one).
struct CarLoo {
  double divide_conquer_mm = 0, single_pca_mm = 0, retrieval_mm = 0;
};
void to_json(nlohmann::json& j, const CarLoo& l);
void from_json(const nlohmann::json& j, CarLoo& l);

struct ClusterSummary {
  int index = 0, size = 0;
  std::vector<std::string> members;  // mesh names
  int components = 0;
  std::vector<double> variance, variance_ratio;  // per component (metres², fraction)
  double loo_mm = 0;                             // mean over members; NaN (null) when none was measured
};
void to_json(nlohmann::json& j, const ClusterSummary& c);
void from_json(const nlohmann::json& j, ClusterSummary& c);

struct PcaRecord {
  std::vector<ClusterSummary> clusters;
  std::map<std::string, CarLoo> loo;  // by mesh name
  std::string loo_table;              // Markdown (pca/shape_space.h, loo_table)
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PcaRecord, clusters, loo, loo_table)

enum class CarStatus { Converted, Failed };
SHAPE_JSON_ENUM(CarStatus, {{CarStatus::Converted, "converted"}, {CarStatus::Failed, "failed"}})

struct CarRecord {
  int id = -1;  // car_models.csv
  std::string name, category;
  std::string cad, cad_sha256;  // absolute CAD path, its content hash
  CarStatus status = CarStatus::Converted;
  std::string error;              // why it failed; empty when converted
  std::string mesh, mesh_sha256;  // relative to the bundle; empty when failed
  std::optional<ConversionRecord> conversion;
  std::optional<ShapeEval> evaluation, gsnet_evaluation;
  std::optional<int> cluster;
  std::optional<CarLoo> loo;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CarRecord, id, name, category, cad, cad_sha256, status, error, mesh,
                                   mesh_sha256, conversion, evaluation, gsnet_evaluation, cluster, loo)

struct InputFile {
  std::string path, sha256;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(InputFile, path, sha256)

struct TemplateRecord {
  std::string path;  // "(default)" for the built-in template
  std::string sha256;
  long vertices = 0, faces = 0;
  std::string faces_sha256;  // of the face list alone (pipeline/validate_bundle.h, faces_sha256)
  MirrorRecord mirror;       // its left/right vertex map; mirror.npy when symmetric
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(TemplateRecord, path, sha256, vertices, faces, faces_sha256, mirror)

struct BuildInputs {
  std::string cad_dir;
  InputFile models;
  // annotations, intrinsics: absent in a shard's manifest and with landmarks_from or keypoints3d
  std::optional<InputFile> annotations, intrinsics;
  std::optional<std::string> landmarks_from;  // the bundle whose landmark table was transferred
  std::optional<InputFile> keypoints3d;       // the 3D keypoints file the table was selected from
  std::optional<std::string> gsnet;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(BuildInputs, cad_dir, models, annotations, intrinsics, landmarks_from,
                                   keypoints3d, gsnet)

struct LandmarkParams {
  VoteOptions vote;
  RobustVoteOptions robust;
  SurfacePointOptions surface;
  std::string split = "all";
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkParams, vote, robust, surface, split)

struct BuildParams {
  PrepareOptions prepare;
  DeformOptions deform;
  EvalOptions eval;
  std::optional<ClusterOptions> cluster;  // the whole-set steps' options: absent in a shard's manifest
  std::optional<PcaOptions> pca;
  std::optional<LandmarkParams> landmarks;  // absent for a shard, and when the table was transferred
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(BuildParams, prepare, deform, eval, cluster, pca, landmarks)

// What the bundle's files mean, so that it describes itself (docs/shape_space.md; data/schema/).
struct KptsMappingFormat {
  std::string file = "kpts_mapping/kpts_mapping.npy", dtype = "int64";
  std::array<int, 3> shape{};  // (66, top, 2)
  std::string meaning;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(KptsMappingFormat, file, dtype, shape, meaning)

struct AxesFormat {
  std::string x, y, z;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(AxesFormat, x, y, z)

struct BundleFormat {
  std::string units;
  AxesFormat axes;
  double scale = 1;
  std::string blend;
  KptsMappingFormat kpts_mapping;
  std::string mirror, keypoints;
  std::string surface_points;  // kpts_mapping/surface_points.json, in words
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(BundleFormat, units, axes, scale, blend, kpts_mapping, mirror, keypoints,
                                   surface_points)

// The format block of a bundle whose landmark table keeps `top` candidates per keypoint.
BundleFormat bundle_format(int top);

// landmarks.json of a bundle whose table was transferred from another (landmarks/transfer_landmarks.h).
// The source's kpts_mapping/surface_points.json, carried into the bundle byte for byte.
struct CarriedSurfacePoints {
  std::string from;    // the source file
  std::string sha256;  // of it (and of the copy)
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CarriedSurfacePoints, from, sha256)

struct LandmarkTransferRecord {
  std::string transferred_from;  // the source bundle
  std::string source_faces_sha256;
  KeypointSummary keypoints;
  nlohmann::json details = nlohmann::json::object();   // the transfer's per-keypoint figures
  std::optional<CarriedSurfacePoints> surface_points;  // null: the source has none, none written
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LandmarkTransferRecord, transferred_from, source_faces_sha256, keypoints,
                                   details, surface_points)

struct RunCounts {
  int cars = 0;                                // cars this run was responsible for
  int computed = 0, reused = 0, imported = 0;  // conversions computed, skipped as done, taken from shards
  int failed = 0;                              // cars whose conversion or evaluation failed
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RunCounts, cars, computed, reused, imported, failed)

struct ShardRecord {
  int index = 0, count = 1;
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ShardRecord, index, count)

// Whether runtime/shape_basis.h loads the bundle.
struct RuntimeCheck {
  bool loadable = false;
  int clusters = 0, components = 0;  // when loadable
  std::string reason;                // when not
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RuntimeCheck, loadable, clusters, components, reason)

struct Manifest {
  std::string tool = "shapekit", version, created;  // created: ISO 8601, UTC
  bool complete = false;                            // false for a shard (or an unfinished build)
  BundleFormat format;
  TemplateRecord templ;  // key "template"
  BuildInputs inputs;
  BuildParams params;
  std::vector<CarRecord> cars;               // in car_models.csv order
  std::vector<ClusterSummary> clusters;      // empty for a shard
  std::optional<LandmarksRecord> landmarks;  // the vote's (landmarks.json); absent for a shard
  std::optional<LandmarkTransferRecord> landmarks_transfer;  // instead, with --landmarks-from
  std::optional<Keypoints3dRecord> landmarks_keypoints3d;    // instead, with --keypoints3d
  std::optional<KeypointSummary> keypoints;                  // keypoints.json in short; absent for a shard
  std::map<std::string, std::string> files;                  // bundle file (relative) → sha256
  std::map<std::string, double> timings;                     // step → seconds ("convert_s", ..., "total_s")
  RunCounts run;
  std::optional<ShardRecord> shard;
  std::optional<RuntimeCheck> runtime;  // absent for a shard
};
void to_json(nlohmann::json& j, const Manifest& m);
void from_json(const nlohmann::json& j, Manifest& m);

// Reads BUNDLE/manifest.json. Throws shape::Error naming the file when it is missing, not JSON, or not a
// manifest (a missing key, a wrong type: nlohmann's reason quoted).
Manifest read_manifest(const std::filesystem::path& bundle);

}  // namespace shape
