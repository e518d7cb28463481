#include "libshape/landmarks/keypoints3d.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>

#include "libshape/core/car_keypoints.h"
#include "libshape/core/error.h"

namespace shape {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

[[noreturn]] void fail(const fs::path& file, const std::string& why) {
  throw Error("'" + file.string() + "': " + why);
}

// Mean length of the undirected edges of F on V.
double mean_edge_length(const Eigen::MatrixXd& V, const std::set<std::pair<int, int>>& edges) {
  double sum = 0;
  for (const auto& [a, b] : edges) sum += (V.row(a) - V.row(b)).norm();
  return sum / static_cast<double>(edges.size());
}

}  // namespace

const std::string& keypoints3d_frame_rule() {
  static const std::string rule =
      "frame cad: each point in its CAD file's own coordinates and unit, mapped into the bundle frame by "
      "that model's conversion record's preparation.frame (scale * rotation * p + translation)";
  return rule;
}

const std::string& keypoints3d_confidence_rule() {
  static const std::string rule =
      "exp(-d / spacing), d the mean over the models with a point of the distance from the point to the "
      "landmark vertex on that model, spacing the mean edge length of the converted meshes";
  return rule;
}

Keypoints3dFile read_keypoints3d(const fs::path& file) {
  std::ifstream in(file);
  if (!in) fail(file, "cannot be read");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail(file, std::string("not JSON (") + e.what() + ")");
  }
  if (!j.is_object())
    fail(file, "not a 3D keypoints file (expected an object with \"frame\" and \"models\")");
  if (!j.contains("frame") || j["frame"] != "cad")
    fail(file, "\"frame\" must be \"cad\" (each point in its CAD file's own coordinates and unit)");
  if (!j.contains("models") || !j["models"].is_object() || j["models"].empty())
    fail(file, "\"models\" must be a non-empty object: CAD model name -> 66 points");
  Keypoints3dFile out;
  if (j.contains("names")) {
    const nlohmann::json& n = j["names"];
    std::set<std::string> seen;
    if (n.is_array())
      for (const auto& s : n)
        if (s.is_string() && !s.get<std::string>().empty() && seen.insert(s.get<std::string>()).second)
          out.names.push_back(s.get<std::string>());
    if (out.names.size() != static_cast<size_t>(kNumCarKeypoints) || n.size() != out.names.size())
      fail(file, "\"names\" must list 66 distinct non-empty keypoint names");
  }
  for (const auto& [name, list] : j["models"].items()) {
    if (!list.is_array())
      fail(file, "model '" + name + "': expected a list of 66 points ([x, y, z] or null each)");
    if (list.size() != static_cast<size_t>(kNumCarKeypoints))
      fail(file, "model '" + name + "': " + std::to_string(list.size()) +
                     " points, expected 66 ([x, y, z] or null each)");
    Eigen::MatrixXd P(kNumCarKeypoints, 3);
    for (int k = 0; k < kNumCarKeypoints; ++k) {
      const nlohmann::json& p = list[static_cast<size_t>(k)];
      if (p.is_null()) {
        P.row(k).setConstant(kNaN);
        continue;
      }
      // JSON numbers are finite: NaN, Infinity or an overflowing literal already fail the parse above.
      bool ok = p.is_array() && p.size() == 3;
      for (int c = 0; ok && c < 3; ++c) {
        ok = p[static_cast<size_t>(c)].is_number();
        if (ok) P(k, c) = p[static_cast<size_t>(c)].get<double>();
      }
      if (!ok)
        fail(file, "model '" + name + "', keypoint " + std::to_string(k) +
                       ": expected [x, y, z] or null, got " + p.dump());
    }
    out.models.emplace(name, std::move(P));
  }
  return out;
}

void check_keypoints3d_models(const Keypoints3dFile& points, const fs::path& file,
                              const std::vector<std::string>& model_names) {
  const std::set<std::string> known(model_names.begin(), model_names.end());
  for (const auto& [name, P] : points.models)
    if (!known.count(name)) fail(file, "model '" + name + "' is not a model of the CAD set (car_models.csv)");
  for (const std::string& name : model_names)
    if (!points.models.count(name))
      fail(file, "no points for model '" + name + "' (list every model; null marks an unknown point)");
}

std::vector<Eigen::MatrixXd> keypoints3d_in_bundle_frame(const Keypoints3dFile& points, const fs::path& file,
                                                         const std::vector<std::string>& names,
                                                         const std::vector<CanonicalFrame>& frames) {
  if (names.size() != frames.size())
    throw Error("3D keypoints: " + std::to_string(names.size()) + " models, " +
                std::to_string(frames.size()) + " frames");
  std::vector<Eigen::MatrixXd> out(names.size());
  for (size_t i = 0; i < names.size(); ++i) {
    const auto it = points.models.find(names[i]);
    if (it == points.models.end()) fail(file, "no points for model '" + names[i] + "'");
    apply_frame(frames[i], it->second, out[i]);
  }
  return out;
}

Keypoints3dSelection select_keypoints3d(const std::vector<Eigen::MatrixXd>& meshes,
                                        const std::vector<Eigen::MatrixXd>& points, const Eigen::MatrixXi& F,
                                        int top, const std::string& what) {
  if (meshes.empty()) throw Error("3D keypoints: no meshes");
  if (points.size() != meshes.size())
    throw Error("3D keypoints: " + std::to_string(points.size()) + " point sets for " +
                std::to_string(meshes.size()) + " meshes");
  if (top < 1) throw Error("3D keypoints: top " + std::to_string(top) + ", expected at least 1");
  const Eigen::Index n = meshes[0].rows();
  for (const auto& V : meshes)
    if (V.rows() != n || V.cols() != 3) throw Error("3D keypoints: the meshes do not share one vertex count");
  for (const auto& P : points)
    if (P.rows() != kNumCarKeypoints || P.cols() != 3) throw Error("3D keypoints: a point set is not 66 × 3");
  if (F.rows() == 0 || F.cols() != 3 || F.minCoeff() < 0 || F.maxCoeff() >= n)
    throw Error("3D keypoints: faces empty or naming a vertex outside the meshes");

  std::set<std::pair<int, int>> edges;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = F(f, c), b = F(f, (c + 1) % 3);
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  double spacing = 0;
  for (const auto& V : meshes) spacing += mean_edge_length(V, edges) / static_cast<double>(meshes.size());

  const int M = static_cast<int>(meshes.size());
  Keypoints3dSelection out;
  out.spacing_mm = 1000.0 * spacing;
  out.table.resize(kNumCarKeypoints);
  for (int k = 0; k < kNumCarKeypoints; ++k) {
    struct Tally {
      long long votes = 0;
      double distance = 0;  // summed over the votes
    };
    std::map<int, Tally> tally;
    int with_point = 0;
    double nearest_sum = 0;
    for (int m = 0; m < M; ++m) {
      const Eigen::RowVector3d p = points[m].row(k);
      if (!p.allFinite()) continue;
      Eigen::Index v = 0;
      const double d2 = (meshes[m].rowwise() - p).rowwise().squaredNorm().minCoeff(&v);
      Tally& t = tally[static_cast<int>(v)];
      ++t.votes;
      t.distance += std::sqrt(d2);
      nearest_sum += std::sqrt(d2);
      ++with_point;
    }
    if (with_point == 0)
      throw Error("'" + what + "': keypoint " + std::to_string(k) + " has a point on no converted model");
    struct Ranked {
      int vertex;
      long long votes;
      double mean;
    };
    std::vector<Ranked> ranked;
    for (const auto& [v, t] : tally)
      ranked.push_back({v, t.votes, t.distance / static_cast<double>(t.votes)});
    std::sort(ranked.begin(), ranked.end(), [](const Ranked& a, const Ranked& b) {
      if (a.votes != b.votes) return a.votes > b.votes;
      if (a.mean != b.mean) return a.mean < b.mean;
      return a.vertex < b.vertex;
    });
    for (size_t i = 0; i < ranked.size() && i < static_cast<size_t>(top); ++i)
      out.table[k].push_back({ranked[i].vertex, ranked[i].votes, 0.0});

    Keypoint3dFigures f;
    f.keypoint = k;
    f.vertex = ranked[0].vertex;
    f.votes = ranked[0].votes;
    f.margin = ranked[0].votes - (ranked.size() > 1 ? ranked[1].votes : 0);
    if (ranked.size() > 1) f.runner_up = LandmarkRunnerUp{ranked[1].vertex, ranked[1].votes};
    f.models_with_point = with_point;
    double landmark_sum = 0;
    for (int m = 0; m < M; ++m) {
      const Eigen::RowVector3d p = points[m].row(k);
      if (p.allFinite()) landmark_sum += (meshes[m].row(f.vertex) - p).norm();
    }
    const double d = landmark_sum / with_point;
    f.mean_distance_mm = 1000.0 * d;
    f.mean_nearest_mm = 1000.0 * nearest_sum / with_point;
    f.confidence = std::exp(-d / spacing);
    out.keypoints.push_back(std::move(f));
  }
  std::map<int, std::vector<int>> by_vertex;
  for (const auto& f : out.keypoints) by_vertex[f.vertex].push_back(f.keypoint);
  for (auto& f : out.keypoints)
    for (int other : by_vertex[f.vertex])
      if (other != f.keypoint) f.shares_vertex_with.push_back(other);
  for (const auto& [vertex, ks] : by_vertex)
    if (ks.size() > 1) out.shared_vertices.push_back(ks);
  return out;
}

KeypointRecord keypoints3d_keypoint_record(const Keypoints3dFile& file_points, const std::string& file,
                                           const Keypoints3dSelection& selection,
                                           const std::vector<Eigen::MatrixXd>& meshes,
                                           const Eigen::VectorXi& mirror) {
  KeypointRecord r;
  r.source = "keypoints3d";
  if (file_points.names.empty()) {
    r.names = apollocar3d_keypoint_names();
    r.names_source = "data/apollocar3d_keypoints.json";
  } else {
    r.names = file_points.names;
    r.names_source = "keypoints3d";
  }
  std::vector<double> mean_mm;
  std::vector<int> with_point;
  for (const auto& f : selection.keypoints) {
    r.landmarks.push_back(f.vertex);
    r.confidence.push_back(f.confidence);
    mean_mm.push_back(f.mean_distance_mm);
    with_point.push_back(f.models_with_point);
  }
  set_flip_pairs(r, derive_flip_pairs(meshes, selection.table, mirror));
  r.details = {{"keypoints3d", file},
               {"spacing_mm", selection.spacing_mm},
               {"mean_distance_mm", mean_mm},
               {"models_with_point", with_point},
               {"confidence_rule", keypoints3d_confidence_rule()}};
  return r;
}

}  // namespace shape
