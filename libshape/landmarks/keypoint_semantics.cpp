#include "libshape/landmarks/keypoint_semantics.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "libshape/core/error.h"
#include "libshape/io/annotations.h"
#include "libshape/io/atomic_write.h"
#include "libshape/landmarks/keypoint_names_data.h"

namespace shape {

const std::vector<std::string>& apollocar3d_keypoint_names() {
  static const std::vector<std::string> names =
      nlohmann::json::parse(generated::kApolloCar3dKeypointsJson).at("names").get<std::vector<std::string>>();
  return names;
}

namespace {

nlohmann::json read_json_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error("'" + path.string() + "': cannot be read");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw Error("'" + path.string() + "': not JSON (" + e.what() + ")");
  }
}

}  // namespace

std::vector<std::string> keypoint_names_for(const std::filesystem::path& annotations, std::string& source) {
  const nlohmann::json j = read_json_file(annotations);
  std::vector<std::string> found;
  if (j.contains("categories") && j["categories"].is_array())
    for (const auto& c : j["categories"]) {
      if (!c.contains("keypoints") || !c["keypoints"].is_array() || c["keypoints"].size() != kNumCarKeypoints)
        continue;
      std::vector<std::string> names;
      for (const auto& n : c["keypoints"])
        if (n.is_string() && !n.get<std::string>().empty()) names.push_back(n.get<std::string>());
      if (names.size() != static_cast<size_t>(kNumCarKeypoints)) continue;
      if (!found.empty() && names != found)
        throw Error("'" + annotations.string() + "': categories list different keypoint names");
      found = names;
    }
  if (!found.empty()) {
    source = "annotations";
    return found;
  }
  source = "data/apollocar3d_keypoints.json";
  return apollocar3d_keypoint_names();
}

const std::string& flip_pairs_rule() {
  static const std::string rule =
      "vote distributions of the table candidates, mirrored by the mirror map or reflected; half energy "
      "distance, symmetrised, mean over cars; greedy cheapest-first matching, self pairs allowed";
  return rule;
}

FlipPairs derive_flip_pairs(const std::vector<Eigen::MatrixXd>& meshes,
                            const std::vector<std::vector<LandmarkCandidate>>& candidates,
                            const Eigen::VectorXi& mirror) {
  if (meshes.empty()) throw Error("flip pairs: no meshes");
  const Eigen::Index n = meshes[0].rows();
  for (const auto& V : meshes)
    if (V.rows() != n || V.cols() != 3) throw Error("flip pairs: the meshes do not share one vertex count");
  for (const auto& list : candidates)
    for (const auto& c : list)
      if (c.vertex < 0 || c.vertex >= n)
        throw Error("flip pairs: candidate vertex " + std::to_string(c.vertex) + " out of range");
  if (mirror.size() != 0 && mirror.size() != n)
    throw Error("flip pairs: the mirror map has " + std::to_string(mirror.size()) + " entries for " +
                std::to_string(n) + " vertices");
  const int K = static_cast<int>(candidates.size());
  std::vector<bool> present(K, false);
  for (int k = 0; k < K; ++k)
    for (const auto& c : candidates[k]) present[k] = present[k] || c.votes > 0;

  // Per keypoint its vote weights (summing to 1) over its candidates.
  std::vector<std::vector<std::pair<int, double>>> dist(K);
  for (int k = 0; k < K; ++k) {
    double total = 0;
    for (const auto& c : candidates[k])
      if (c.votes > 0) total += static_cast<double>(c.votes);
    for (const auto& c : candidates[k])
      if (c.votes > 0) dist[k].push_back({c.vertex, static_cast<double>(c.votes) / total});
  }
  // E|A − B| for A, B drawn independently from the weighted points (a, wa) and (b, wb).
  auto expected_distance = [](const Eigen::MatrixXd& a, const Eigen::VectorXd& wa, const Eigen::MatrixXd& b,
                              const Eigen::VectorXd& wb) {
    double e = 0;
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      for (Eigen::Index j = 0; j < b.rows(); ++j) e += wa(i) * wb(j) * (a.row(i) - b.row(j)).norm();
    return e;
  };

  Eigen::MatrixXd cost = Eigen::MatrixXd::Zero(K, K);
  Eigen::MatrixXi nearest_votes = Eigen::MatrixXi::Zero(K, K);
  std::vector<Eigen::MatrixXd> X(K), M(K);  // per keypoint: its candidates' positions, their mirror images
  std::vector<Eigen::VectorXd> w(K);
  std::vector<double> spread_x(K), spread_m(K);
  Eigen::MatrixXd d(K, K);
  for (const auto& V : meshes) {
    const double plane = 0.5 * (V.col(0).minCoeff() + V.col(0).maxCoeff());
    for (int k = 0; k < K; ++k) {
      if (!present[k]) continue;
      const Eigen::Index m = static_cast<Eigen::Index>(dist[k].size());
      X[k].resize(m, 3);
      M[k].resize(m, 3);
      w[k].resize(m);
      for (Eigen::Index i = 0; i < m; ++i) {
        const int v = dist[k][i].first;
        X[k].row(i) = V.row(v);
        M[k].row(i) = mirror.size() ? Eigen::RowVector3d(V.row(mirror(v)))
                                    : Eigen::RowVector3d(2 * plane - V(v, 0), V(v, 1), V(v, 2));
        w[k](i) = dist[k][i].second;
      }
      spread_x[k] = expected_distance(X[k], w[k], X[k], w[k]);
      spread_m[k] = expected_distance(M[k], w[k], M[k], w[k]);
    }
    // d(k, j): half the energy distance between k's mirrored candidates and j's, ≥ 0, = 0 only for equal
    // distributions, and |mirror(p_k) − p_j| when both are single points.
    for (int k = 0; k < K; ++k)
      for (int j = 0; j < K; ++j)
        d(k, j) = present[k] && present[j] ? std::max(0.0, expected_distance(M[k], w[k], X[j], w[j]) -
                                                               0.5 * spread_m[k] - 0.5 * spread_x[j])
                                           : INFINITY;
    for (int k = 0; k < K; ++k) {
      if (!present[k]) continue;
      int best = -1;
      double best_d = INFINITY;
      for (int j = 0; j < K; ++j) {
        if (!present[j]) continue;
        cost(k, j) += 0.5 * (d(k, j) + d(j, k));
        if (d(k, j) < best_d) best_d = d(k, j), best = j;
      }
      ++nearest_votes(k, best);
    }
  }
  cost /= static_cast<double>(meshes.size());

  struct Edge {
    double cost;
    int a, b;
  };
  std::vector<Edge> edges;
  for (int a = 0; a < K; ++a)
    for (int b = a; b < K; ++b)
      if (present[a] && present[b]) edges.push_back({cost(a, b), a, b});
  std::sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) {
    return x.cost != y.cost ? x.cost < y.cost : std::make_pair(x.a, x.b) < std::make_pair(y.a, y.b);
  });
  FlipPairs out;
  out.method = mirror.size() ? "mirror_map" : "reflection";
  out.partner.assign(K, -1);
  out.agreement.assign(K, 0.0);
  out.distance_mm.assign(K, 0.0);
  for (const Edge& e : edges) {
    if (out.partner[e.a] >= 0 || out.partner[e.b] >= 0) continue;
    out.partner[e.a] = e.b;
    out.partner[e.b] = e.a;
  }
  for (int k = 0; k < K; ++k)
    if (out.partner[k] >= 0) {
      out.agreement[k] = nearest_votes(k, out.partner[k]) / static_cast<double>(meshes.size());
      out.distance_mm[k] = 1000.0 * cost(k, out.partner[k]);
    }
  return out;
}

void set_flip_pairs(KeypointRecord& r, const FlipPairs& pairs) {
  r.partner = pairs.partner;
  r.pair_agreement = pairs.agreement;
  r.pair_distance_mm = pairs.distance_mm;
  r.pairs_method = pairs.method;
  r.flip_pairs.clear();
  for (int k = 0; k < static_cast<int>(pairs.partner.size()); ++k)
    if (pairs.partner[k] > k) r.flip_pairs.push_back({k, pairs.partner[k]});
}

KeypointRecord vote_keypoint_record(const std::filesystem::path& annotations,
                                    const std::vector<LandmarkKeypoint>& vote_keypoints,
                                    const std::vector<std::vector<LandmarkCandidate>>& candidates,
                                    const std::vector<Eigen::MatrixXd>& meshes,
                                    const Eigen::VectorXi& mirror) {
  if (vote_keypoints.size() != static_cast<size_t>(kNumCarKeypoints))
    throw Error("keypoint record: the vote lists " + std::to_string(vote_keypoints.size()) +
                " keypoints, expected " + std::to_string(kNumCarKeypoints));
  KeypointRecord r;
  r.source = "vote";
  r.names = keypoint_names_for(annotations, r.names_source);
  for (const LandmarkKeypoint& k : vote_keypoints) {
    r.landmarks.push_back(k.vertex);
    r.confidence.push_back(k.cars_voting > 0 ? static_cast<double>(k.votes) / k.cars_voting : 0.0);
  }
  set_flip_pairs(r, derive_flip_pairs(meshes, candidates, mirror));
  return r;
}

KeypointSummary keypoint_summary(const KeypointRecord& r) {
  return {r.source, r.names_source, r.pairs_method, r.flip_pairs, r.confidence, "keypoints.json"};
}

void to_json(nlohmann::json& j, const KeypointRecord& r) {
  j = {{"source", r.source},
       {"names", r.names},
       {"names_source", r.names_source},
       {"landmarks", r.landmarks},
       {"confidence", r.confidence},
       {"partner", r.partner},
       {"flip_pairs", r.flip_pairs},
       {"pair_agreement", r.pair_agreement},
       {"pair_distance_mm", r.pair_distance_mm},
       {"pairs_method", r.pairs_method},
       {"details", r.details}};
}

void from_json(const nlohmann::json& j, KeypointRecord& r) {
  j.at("source").get_to(r.source);
  j.at("names").get_to(r.names);
  j.at("names_source").get_to(r.names_source);
  j.at("landmarks").get_to(r.landmarks);
  j.at("confidence").get_to(r.confidence);
  j.at("partner").get_to(r.partner);
  j.at("flip_pairs").get_to(r.flip_pairs);
  j.at("pair_agreement").get_to(r.pair_agreement);
  j.at("pair_distance_mm").get_to(r.pair_distance_mm);
  j.at("pairs_method").get_to(r.pairs_method);
  r.details = j.value("details", nlohmann::json::object());
}

KeypointRecord read_keypoint_record(const std::filesystem::path& file) {
  const nlohmann::json j = read_json_file(file);
  KeypointRecord r;
  try {
    r = j.get<KeypointRecord>();
  } catch (const std::exception& e) {
    throw Error("'" + file.string() + "': not a keypoint record (" + e.what() + ")");
  }
  const size_t K = r.names.size();
  if (K != static_cast<size_t>(kNumCarKeypoints) || r.landmarks.size() != K || r.confidence.size() != K ||
      r.partner.size() != K || r.pair_agreement.size() != K || r.pair_distance_mm.size() != K)
    throw Error("'" + file.string() + "': the lists do not have one entry for each of the 66 keypoints");
  return r;
}

void write_keypoint_record(const std::filesystem::path& file, const KeypointRecord& r) {
  write_text_atomically(file, nlohmann::json(r).dump(2) + "\n");
}

}  // namespace shape
