#pragma once
// Landmarks for a CAD set without street-image annotations: per CAD model, the 66 keypoints as 3D points
// (`shapekit build --keypoints3d FILE`; docs/landmarks.md, "3D keypoints"). Each model's point picks its
// converted mesh's nearest vertex; the models then vote, as the image vote does, for the landmark table.
//
// File (JSON):
//   {"frame": "cad",
//    "names": [66 keypoint names]                          (optional; default ApolloCar3D's),
//    "models": {"<CAD model name>": [66 × ([x, y, z] or null)], ...}}
// Frame: "cad" is the only one: a point is in its CAD file's own coordinates and unit, as the file stores
// them (what a viewer of that file shows), and is mapped into the bundle frame by that model's recorded
// preparation frame (mesh/canonical_frame.h: canonical = scale · rotation · p + translation, the conversion
// record's preparation.frame) — the same map the evaluation applies to the CAD. null: the point is unknown
// on that model. Keypoint order: annotation order (ApolloCar3D's when no names are given).
//
// Selection. Per model m and keypoint k with a point p_mk (bundle frame): its nearest vertex v_mk of the
// model's converted mesh (exact, brute force) is one vote. Per keypoint the vertices are ranked by votes,
// equal votes by the smaller mean distance |V_m[v] − p_mk| of those votes, then the lower vertex id; the top
// `top` form the kpts_mapping row (GSNet's layout), the first is the landmark.
// Confidence of landmark k: exp(−d_k / s), d_k the mean over the models with a point of the distance from
// p_mk to the landmark vertex on model m (a model whose own nearest vertex is another one counts with its
// larger distance), s the vertex spacing (the mean edge length of the converted meshes).
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "libshape/core/json_util.h"
#include "libshape/landmarks/keypoint_semantics.h"
#include "libshape/landmarks/landmarks_record.h"
#include "libshape/landmarks/vote_landmarks.h"
#include "libshape/mesh/canonical_frame.h"

namespace shape {

struct Keypoints3dFile {
  std::vector<std::string> names;                 // 66, or empty when the file gives none
  std::map<std::string, Eigen::MatrixXd> models;  // CAD model name → 66 × 3, CAD frame; unknown: a NaN row
};

// Reads FILE. Throws shape::Error naming the file, in one line, when it cannot be read or is not JSON, its
// "frame" is missing or not "cad", "models" is missing or not an object, "names" is present but not 66
// distinct non-empty strings, a model does not list 66 entries, or an entry is neither null nor 3 numbers
// (NaN, infinities and overflowing literals are not JSON: the parse refuses them).
Keypoints3dFile read_keypoints3d(const std::filesystem::path& file);

// Checks the file's models against the CAD set's names (car_models.csv). Throws shape::Error naming `file`
// for a model the set does not have and for a model of the set the file does not list.
void check_keypoints3d_models(const Keypoints3dFile& points, const std::filesystem::path& file,
                              const std::vector<std::string>& model_names);

// The points of the models `names` mapped into the bundle frame, model i by frames[i] (apply_frame;
// unknown points stay NaN rows), in names' order. Throws shape::Error naming `file` when a name has no
// entry, and when names and frames differ in length.
std::vector<Eigen::MatrixXd> keypoints3d_in_bundle_frame(const Keypoints3dFile& points,
                                                         const std::filesystem::path& file,
                                                         const std::vector<std::string>& names,
                                                         const std::vector<CanonicalFrame>& frames);

// The per-keypoint figures of the selection (landmarks.json's keypoints).
struct Keypoint3dFigures {
  int keypoint = 0;
  int vertex = -1;                  // the landmark
  long long votes = 0, margin = 0;  // models whose nearest vertex it is; over the runner-up
  std::optional<LandmarkRunnerUp> runner_up;
  int models_with_point = 0;
  double mean_distance_mm = 0;          // d_k above
  double mean_nearest_mm = 0;           // mean over those models of the distance to their own nearest vertex
  double confidence = 0;                // exp(−d_k / spacing)
  std::vector<int> shares_vertex_with;  // other keypoints with the same landmark vertex
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Keypoint3dFigures, keypoint, vertex, votes, margin, runner_up,
                                   models_with_point, mean_distance_mm, mean_nearest_mm, confidence,
                                   shares_vertex_with)

struct Keypoints3dSelection {
  std::vector<std::vector<LandmarkCandidate>> table;  // per keypoint, best first, at most `top`
  std::vector<Keypoint3dFigures> keypoints;           // 66
  std::vector<std::vector<int>> shared_vertices;      // groups of keypoints whose landmark is one vertex
  double spacing_mm = 0;
};

// Selects the landmarks from `points` (per model 66 × 3 in the bundle frame, NaN rows unknown) on `meshes`
// (per model n × 3, one topology with faces F, metres, bundle frame; same order as points), keeping `top`
// candidates. Throws shape::Error when meshes is empty or its size differs from points', a mesh's vertex
// count differs, a points matrix is not 66 × 3, F is empty or names a vertex outside [0, n), top < 1, or
// a keypoint has a point on no model (`what`, the file, named).
Keypoints3dSelection select_keypoints3d(const std::vector<Eigen::MatrixXd>& meshes,
                                        const std::vector<Eigen::MatrixXd>& points, const Eigen::MatrixXi& F,
                                        int top, const std::string& what);

// The rules in words, for the records: how a point reaches the bundle frame, how confidence is computed.
const std::string& keypoints3d_frame_rule();
const std::string& keypoints3d_confidence_rule();

// landmarks.json of a bundle whose table came from 3D keypoints, and the manifest's
// "landmarks_keypoints3d": one record.
struct Keypoints3dRecord {
  std::string file, sha256;  // the points file as given, its content hash
  std::string frame = "cad";
  std::string frame_rule;           // the map into the bundle frame, in words
  std::vector<std::string> models;  // the models whose points were used, in the mesh set's order
  int top = 10;
  double spacing_mm = 0;
  std::string confidence_rule;
  std::vector<std::vector<int>> shared_vertices;  // groups of keypoints whose landmark is one vertex
  std::vector<Keypoint3dFigures> keypoints;
  KeypointSummary summary;  // keypoints.json in short
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Keypoints3dRecord, file, sha256, frame, frame_rule, models, top,
                                   spacing_mm, confidence_rule, shared_vertices, keypoints, summary)

// The keypoints.json record of a selection: source "keypoints3d", names from the file (names_source
// "keypoints3d") or ApolloCar3D's, the landmarks and confidences, flip pairs derived from the table on
// `meshes` with `mirror` (derive_flip_pairs), details: the file and the per-keypoint distances.
KeypointRecord keypoints3d_keypoint_record(const Keypoints3dFile& file_points, const std::string& file,
                                           const Keypoints3dSelection& selection,
                                           const std::vector<Eigen::MatrixXd>& meshes,
                                           const Eigen::VectorXi& mirror);

}  // namespace shape
