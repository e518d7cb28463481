#pragma once
// What each of the 66 landmarks means beyond its vertex id: its name, its left/right flip partner and how
// far the table can be trusted. Stored in a bundle as keypoints.json (KeypointRecord, docs/landmarks.md) and
// returned by the runtime (runtime/shape_basis.h).
//
// Names come from the annotations' COCO `categories[].keypoints` when they name all 66 (the synthetic set
// does), else from ApolloCar3D's list in data/apollocar3d_keypoints.json (compiled in: its annotation file
// leaves the names empty).
//
// Flip pairs are derived, not copied. On each converted car a keypoint is where its votes are: the
// distribution of its candidate vertices (the kpts_mapping table's entries) weighted by their votes; its
// mirror image is the same distribution over the candidates' mirror vertices (the template's mirror map),
// or, without one, reflected about the car's plane x = (min x + max x) / 2. Keypoints k and j are compared
// by half the energy distance between k's mirrored distribution P and j's distribution Q,
//   d(k, j) = E|P − Q| − (E|P − P'| + E|Q − Q'|) / 2   (P, P' ~ P and Q, Q' ~ Q independent),
// which is 0 exactly when the two distributions are equal, grows with how far apart they lie, and is
// |mirror(p_k) − p_j| for single points. Unlike the distance between the distributions' means, it is not
// pulled by a few far-off votes (a 2D keypoint voting for a vertex that projects near it but lies elsewhere
// on the car), and unlike the landmark vertex alone it uses all the evidence (docs/landmarks.md compares
// the three). The cost of pairing k and j is the mean over cars of (d(k, j) + d(j, k)) / 2 (j = k: a
// keypoint on the plane, whose distribution is its own mirror image); pairs are taken cheapest first while
// both keypoints are free (a greedy perfect matching), so every keypoint gets a partner or itself.
// `agreement` says how often that partner is also the keypoint nearest (smallest d) car by car.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "libshape/landmarks/landmarks_record.h"
#include "libshape/landmarks/vote_landmarks.h"

namespace shape {

// ApolloCar3D's 66 keypoint names, in annotation order.
const std::vector<std::string>& apollocar3d_keypoint_names();

// The names of `annotations`' keypoints: its categories' `keypoints` lists when one of them holds 66
// non-empty names (all such lists equal), else ApolloCar3D's. `source` gets "annotations" or
// "data/apollocar3d_keypoints.json". Throws shape::Error naming the file when it cannot be read or is not
// JSON, or when two categories list different names.
std::vector<std::string> keypoint_names_for(const std::filesystem::path& annotations, std::string& source);

struct FlipPairs {
  std::vector<int> partner;         // per keypoint: its partner, itself (on the plane), or −1 (no landmark)
  std::vector<double> agreement;    // fraction of cars on which the partner is the keypoint nearest the
                                    // mirror image (1: every car agrees)
  std::vector<double> distance_mm;  // the pair's cost (above), millimetres for meshes in metres
  std::string method;               // "mirror_map" or "reflection"
};

// Flip partners from `candidates` (per keypoint its (vertex, votes) list, best first; an empty list or
// zero votes: no landmark, partner −1), on `meshes` (each n × 3, one topology, metres, CAD frame), with the
// template's mirror map (`mirror`, n entries, or empty for reflection). Throws shape::Error when meshes is
// empty, a mesh's vertex count differs, a candidate vertex is outside [0, n), or mirror is neither empty
// nor n entries.
// derive_flip_pairs' rule in words: part of the cache key of every step that derives pairs, so that bundles
// built with another rule (the candidates' means, before) are not reused.
const std::string& flip_pairs_rule();

FlipPairs derive_flip_pairs(const std::vector<Eigen::MatrixXd>& meshes,
                            const std::vector<std::vector<LandmarkCandidate>>& candidates,
                            const Eigen::VectorXi& mirror);

// The bundle's keypoints.json.
struct KeypointRecord {
  std::string source = "vote";     // how the table was made: "vote", "transfer", "keypoints3d"
  std::vector<std::string> names;  // 66
  std::string names_source;
  std::vector<int> landmarks;  // 66 vertex ids (= kpts_mapping.npy[:, 0, 0])
  // Per landmark in [0, 1]: for a vote, the share of the cars voting for the keypoint whose vote went to
  // the landmark vertex; for a transfer, the source's confidence times the local-geometry agreement
  // (landmarks/transfer_landmarks.h); for keypoints3d, exp(−d/ spacing) of the mean 3D distance d.
  std::vector<double> confidence;
  std::vector<int> partner;                    // FlipPairs::partner
  std::vector<std::array<int, 2>> flip_pairs;  // (a, b), a < b, every mutual pair once
  std::vector<double> pair_agreement, pair_distance_mm;
  std::string pairs_method;
  nlohmann::json details = nlohmann::json::object();  // the source's extra figures (transfer, rejection)
};
void to_json(nlohmann::json& j, const KeypointRecord& r);
void from_json(const nlohmann::json& j, KeypointRecord& r);

// Fills partner, flip_pairs, pair_agreement, pair_distance_mm and pairs_method from `pairs`.
void set_flip_pairs(KeypointRecord& r, const FlipPairs& pairs);

// The record of a voted table: names from `annotations` (keypoint_names_for), per keypoint the landmark
// vertex and confidence = votes / cars_voting from `vote_keypoints` (landmarks.json's list), flip pairs from the table's `candidates` on
// `meshes` with `mirror` (derive_flip_pairs). Throws what those throw, and shape::Error when the list has
// not 66 entries.
KeypointRecord vote_keypoint_record(const std::filesystem::path& annotations,
                                    const std::vector<LandmarkKeypoint>& vote_keypoints,
                                    const std::vector<std::vector<LandmarkCandidate>>& candidates,
                                    const std::vector<Eigen::MatrixXd>& meshes,
                                    const Eigen::VectorXi& mirror);

// The manifest's short form: names source, pairs method, the flip pairs, confidence per keypoint.
struct KeypointSummary {
  std::string source, names_source, pairs_method;
  std::vector<std::array<int, 2>> flip_pairs;
  std::vector<double> confidence;
  std::string file = "keypoints.json";
};
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(KeypointSummary, source, names_source, pairs_method, flip_pairs,
                                   confidence, file)
KeypointSummary keypoint_summary(const KeypointRecord& r);

// Reads BUNDLE/keypoints.json. Throws shape::Error naming the file when it cannot be read, is not JSON or
// not a keypoint record, or its lists do not have one entry per keypoint.
KeypointRecord read_keypoint_record(const std::filesystem::path& file);
// Writes it atomically.
void write_keypoint_record(const std::filesystem::path& file, const KeypointRecord& r);

}  // namespace shape
