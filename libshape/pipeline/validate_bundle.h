#pragma once
// `shapekit validate`: every inconsistency of a shape bundle, ours or GSNet's release, one line each.
//
// Checked (files that a bundle may lack — manifest.json, mirror.npy, keypoints.json, clusters.json,
// basis.json, surface_points.json — only when present; GSNet's release has none of them):
//   means and bases   merge_mean_car_model_{k}.obj readable, one vertex count and one face list for all k;
//                     new_merge_{k}_components.npy float (n_k, n, 3), finite, orthonormal rows; no mean
//                     without its basis or the reverse; cluster numbers 0..K−1 without a gap
//   landmark table    kpts_mapping.npy (66, T, 2); vertex ids in [0, n) or the −1 padding; votes ≥ 0 and
//                     non-increasing along T
//   surface_points.json  kpts_mapping/surface_points.json: a SurfacePointsRecord; vertex and face counts and
//                     faces hash those of the means; each point on its face (corners = the face's), weights
//                     ≥ 0 summing to 1; refined from the table's landmark vertex
//   mirror.npy        n entries, an involution; equal to the manifest's map
//   keypoints.json    a keypoint record; 66 distinct non-empty names; landmarks = the table's first column;
//                     partner an involution consistent with flip_pairs; confidences in [0, 1]
//   manifest.json     every listed file's SHA-256; the template's vertex count and faces hash against the
//                     means; per cluster: members, components = the basis's n_k, one variance per component,
//                     ratios in [0, 1]; members of different clusters distinct
// Throws only when `dir` is not a folder.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace shape {

struct BundleReport {
  std::vector<std::string> problems;  // one line each, naming the file
  int clusters = 0, components = 0, vertices = 0;
  bool ours = false;  // a manifest.json from shapekit
};

BundleReport validate_bundle(const std::filesystem::path& dir);

// SHA-256 of a face list as the bundle records it ("faces_sha256"): the 0-based indices as little-endian
// int32, row after row (a, b, c).
std::string faces_sha256(const Eigen::MatrixXi& F);

}  // namespace shape
