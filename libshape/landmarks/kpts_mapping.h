#pragma once
// GSNet's landmark table, kpts_mapping.npy: shape (66, n, 2), per keypoint its n best (vertex id, votes),
// best first. GSNet's own file stores the numbers as '<U4' strings; ours are int64 (GSNet reads either with
// `.astype(int)` and uses [:, 0, 0], the landmark vertices).
#include <filesystem>
#include <vector>

#include "libshape/landmarks/vote_landmarks.h"

namespace shape {

// Writes `vote` as an int64 array (66, top, 2). A keypoint with fewer than `top` candidates is padded with
// (−1, 0). Throws shape::Error when top < 1, `vote` has the wrong number of keypoints, a keypoint has no
// candidate at all (its row would have no landmark), or the file cannot be written.
void write_kpts_mapping(const std::filesystem::path& path, const LandmarkVote& vote, int top);

// Reads a table of either dtype into per-keypoint candidates (padding rows (−1, ·) dropped). Throws
// shape::Error naming the file on read_npy's errors, a shape other than (66, n ≥ 1, 2), a non-integer or
// negative value other than the −1 padding, or a keypoint whose first row is padding.
std::vector<std::vector<LandmarkCandidate>> read_kpts_mapping(const std::filesystem::path& path);

// The landmark vertex ids (first candidate of each keypoint) of a table read by read_kpts_mapping.
std::vector<int> kpts_mapping_landmarks(const std::vector<std::vector<LandmarkCandidate>>& table);

}  // namespace shape
