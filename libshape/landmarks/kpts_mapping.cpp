#include "libshape/landmarks/kpts_mapping.h"
#include "libshape/core/car_keypoints.h"

#include <cmath>
#include <string>

#include "libshape/core/error.h"
#include "libshape/io/npy.h"

namespace shape {

void write_kpts_mapping(const std::filesystem::path& path, const LandmarkVote& vote, int top) {
  if (top < 1) throw Error("kpts_mapping: top must be ≥ 1");
  if (vote.keypoints.size() != static_cast<size_t>(kNumCarKeypoints))
    throw Error("kpts_mapping: the vote has " + std::to_string(vote.keypoints.size()) +
                " keypoints, expected " + std::to_string(kNumCarKeypoints));
  std::vector<double> values;
  values.reserve(static_cast<size_t>(kNumCarKeypoints) * top * 2);
  for (int k = 0; k < kNumCarKeypoints; ++k) {
    const auto& cands = vote.keypoints[k].candidates;
    if (cands.empty())
      throw Error("'" + path.string() + "': keypoint " + std::to_string(k) +
                  " received no vote, so it has no landmark (no car labels it where a vertex is visible)");
    for (int i = 0; i < top; ++i) {
      const bool have = i < static_cast<int>(cands.size());
      values.push_back(have ? cands[i].vertex : -1);
      values.push_back(have ? static_cast<double>(cands[i].votes) : 0);
    }
  }
  write_npy(path,
            make_npy_int64({static_cast<size_t>(kNumCarKeypoints), static_cast<size_t>(top), 2}, values));
}

std::vector<std::vector<LandmarkCandidate>> read_kpts_mapping(const std::filesystem::path& path) {
  const NpyArray a = read_npy(path);
  const std::string file = "'" + path.string() + "'";
  if (a.shape.size() != 3 || a.shape[0] != static_cast<size_t>(kNumCarKeypoints) || a.shape[1] < 1 ||
      a.shape[2] != 2)
    throw Error(file + ": a landmark table must have shape (" + std::to_string(kNumCarKeypoints) + ", n, 2)");
  std::vector<std::vector<LandmarkCandidate>> table(kNumCarKeypoints);
  const size_t n = a.shape[1];
  for (size_t k = 0; k < a.shape[0]; ++k)
    for (size_t i = 0; i < n; ++i) {
      const double vertex = a.number((k * n + i) * 2), votes = a.number((k * n + i) * 2 + 1);
      if (vertex != std::floor(vertex) || votes != std::floor(votes) || vertex < -1 || votes < 0)
        throw Error(file + ": entry [" + std::to_string(k) + ", " + std::to_string(i) +
                    "] is not a (vertex id, votes) pair of non-negative integers");
      if (vertex == -1) continue;
      table[k].push_back({static_cast<int>(vertex), static_cast<long long>(votes), 0.0});
    }
  for (size_t k = 0; k < table.size(); ++k)
    if (table[k].empty() || a.number(k * n * 2) == -1)
      throw Error(file + ": keypoint " + std::to_string(k) + " has no landmark vertex");
  return table;
}

std::vector<int> kpts_mapping_landmarks(const std::vector<std::vector<LandmarkCandidate>>& table) {
  std::vector<int> out;
  for (const auto& row : table) out.push_back(row.empty() ? -1 : row[0].vertex);
  return out;
}

}  // namespace shape
