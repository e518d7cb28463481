#include "libshape/pipeline/validate_bundle.h"

#include <optional>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/io/npy.h"
#include "libshape/io/read_mesh.h"
#include "libshape/landmarks/keypoint_semantics.h"
#include "libshape/pipeline/records.h"
#include "libshape/pipeline/sha256.h"
#include "libshape/template/mirror_record.h"

namespace shape {

namespace fs = std::filesystem;

std::string faces_sha256(const Eigen::MatrixXi& F) {
  std::string bytes;
  bytes.reserve(static_cast<size_t>(F.size()) * 4);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto v = static_cast<uint32_t>(F(f, k));
      for (int b = 0; b < 4; ++b) bytes.push_back(static_cast<char>((v >> (8 * b)) & 0xff));
    }
  return sha256_hex(bytes);
}

namespace {

struct Checker {
  fs::path dir;
  std::vector<std::string>& out;
  void fail(const std::string& file, const std::string& what) { out.push_back(file + ": " + what); }
};

}  // namespace

BundleReport validate_bundle(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw Error("'" + dir.string() + "': not a folder");
  BundleReport rep;
  Checker c{dir, rep.problems};

  // Means and bases.
  std::map<int, fs::path> means, bases;
  const std::string mean_prefix = "merge_mean_car_model_", basis_prefix = "new_merge_";
  auto index_of = [](const std::string& stem, const std::string& prefix, const std::string& suffix) {
    if (stem.rfind(prefix, 0) != 0 || stem.size() <= prefix.size() + suffix.size()) return -1;
    if (stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) != 0) return -1;
    const std::string digits = stem.substr(prefix.size(), stem.size() - prefix.size() - suffix.size());
    if (digits.find_first_not_of("0123456789") != std::string::npos) return -1;
    return std::stoi(digits);
  };
  if (fs::is_directory(dir / "merge_mean_car_shape"))
    for (const auto& e : fs::directory_iterator(dir / "merge_mean_car_shape"))
      if (e.path().extension() == ".obj") {
        const int k = index_of(e.path().stem().string(), mean_prefix, "");
        if (k >= 0) means[k] = e.path();
      }
  if (fs::is_directory(dir / "pca_components"))
    for (const auto& e : fs::directory_iterator(dir / "pca_components"))
      if (e.path().extension() == ".npy") {
        const int k = index_of(e.path().stem().string(), basis_prefix, "_components");
        if (k >= 0) bases[k] = e.path();
      }
  if (means.empty()) c.fail("merge_mean_car_shape/", "no merge_mean_car_model_{k}.obj");
  std::set<int> ks;
  for (const auto& [k, p] : means) ks.insert(k);
  for (const auto& [k, p] : bases) ks.insert(k);
  int expect = 0;
  for (int k : ks) {
    if (k != expect) c.fail("merge_mean_car_shape/", "cluster numbers skip " + std::to_string(expect));
    expect = k + 1;
    if (!means.count(k))
      c.fail("merge_mean_car_shape/merge_mean_car_model_" + std::to_string(k) + ".obj",
             "missing (its basis exists)");
    if (!bases.count(k))
      c.fail("pca_components/new_merge_" + std::to_string(k) + "_components.npy",
             "missing (its mean exists)");
  }
  Eigen::MatrixXi F0;
  int n = -1;
  std::map<int, int> basis_rows;
  for (const auto& [k, p] : means) {
    const std::string rel = "merge_mean_car_shape/" + p.filename().string();
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    try {
      read_mesh(p, V, F);
    } catch (const Error& e) {
      c.fail(rel, std::string("unreadable (") + e.what() + ")");
      continue;
    }
    if (!V.allFinite()) c.fail(rel, "non-finite coordinates");
    if (n < 0) {
      n = static_cast<int>(V.rows());
      F0 = F;
    } else if (V.rows() != n) {
      c.fail(rel, std::to_string(V.rows()) + " vertices, cluster 0 has " + std::to_string(n));
    } else if (F != F0) {
      c.fail(rel, "faces differ from the first mean's");
    }
  }
  rep.vertices = std::max(n, 0);
  for (const auto& [k, p] : bases) {
    const std::string rel = "pca_components/" + p.filename().string();
    NpyArray a;
    try {
      a = read_npy(p);
    } catch (const Error& e) {
      c.fail(rel, std::string("unreadable (") + e.what() + ")");
      continue;
    }
    if (a.dtype != NpyArray::DType::Float64 && a.dtype != NpyArray::DType::Float32) {
      c.fail(rel, "not a float array");
      continue;
    }
    if (a.shape.size() != 3 || a.shape[2] != 3 || (n >= 0 && a.shape[1] != static_cast<size_t>(n))) {
      c.fail(rel, "shape is not (n_k, " + std::to_string(n) + ", 3)");
      continue;
    }
    const Eigen::Index r = static_cast<Eigen::Index>(a.shape[0]),
                       d = static_cast<Eigen::Index>(a.shape[1] * 3);
    basis_rows[k] = static_cast<int>(r);
    rep.components += static_cast<int>(r);
    Eigen::MatrixXd B =
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            a.values.data(), r, d);
    if (!B.allFinite()) {
      c.fail(rel, "non-finite values");
      continue;
    }
    const double tol = a.dtype == NpyArray::DType::Float32 ? 1e-5 : 1e-8;
    const double err = r ? (B * B.transpose() - Eigen::MatrixXd::Identity(r, r)).cwiseAbs().maxCoeff() : 0;
    if (err > tol) c.fail(rel, "rows not orthonormal (|B Bᵀ − I| = " + std::to_string(err) + ")");
  }
  rep.clusters = static_cast<int>(means.size());

  // Landmark table.
  std::vector<int> landmarks;
  const fs::path kp = dir / "kpts_mapping" / "kpts_mapping.npy";
  if (!fs::exists(kp)) {
    c.fail("kpts_mapping/kpts_mapping.npy", "missing");
  } else {
    try {
      const NpyArray a = read_npy(kp);
      if (a.shape.size() != 3 || a.shape[0] != 66 || a.shape[1] == 0 || a.shape[2] != 2) {
        c.fail("kpts_mapping/kpts_mapping.npy", "shape is not (66, T, 2)");
      } else {
        const size_t T = a.shape[1];
        for (size_t k = 0; k < 66; ++k) {
          double prev_votes = INFINITY;
          for (size_t t = 0; t < T; ++t) {
            const double v = a.number((k * T + t) * 2), votes = a.number((k * T + t) * 2 + 1);
            if (t == 0) landmarks.push_back(static_cast<int>(v));
            if (!(v == -1 || (v >= 0 && (n < 0 || v < n) && v == std::floor(v))))
              c.fail("kpts_mapping/kpts_mapping.npy",
                     "keypoint " + std::to_string(k) + " candidate " + std::to_string(t) + " names vertex " +
                         std::to_string(v) + ", outside 0.." + std::to_string(n - 1));
            if (!(votes >= 0) || votes > prev_votes)
              c.fail("kpts_mapping/kpts_mapping.npy", "keypoint " + std::to_string(k) +
                                                          ": votes not non-increasing and ≥ 0 at candidate " +
                                                          std::to_string(t));
            prev_votes = votes;
          }
        }
      }
    } catch (const Error& e) {
      c.fail("kpts_mapping/kpts_mapping.npy", std::string("unreadable (") + e.what() + ")");
    }
  }

  // Surface points.
  const fs::path sp = dir / "kpts_mapping" / "surface_points.json";
  if (fs::exists(sp)) {
    const std::string rel = "kpts_mapping/surface_points.json";
    try {
      std::ifstream in(sp);
      const SurfacePointsRecord r = nlohmann::json::parse(in).get<SurfacePointsRecord>();
      if ((n >= 0 && r.vertex_count != n) || (F0.size() && r.face_count != F0.rows()))
        c.fail(rel, "made for " + std::to_string(r.vertex_count) + " vertices and " +
                        std::to_string(r.face_count) + " faces, the means have " + std::to_string(n) +
                        " and " + std::to_string(F0.rows()));
      else if (F0.size() && r.faces_sha256 != faces_sha256(F0))
        c.fail(rel, "faces_sha256 differs from the means' faces");
      if (r.points.size() != 66 || r.landmark_vertices.size() != 66) {
        c.fail(rel, "not 66 points and 66 landmark vertices");
      } else {
        for (size_t k = 0; k < 66; ++k) {
          const SurfacePoint& p = r.points[k];
          const std::string what = "keypoint " + std::to_string(k) + "'s point";
          if (k < landmarks.size() && r.landmark_vertices[k] != landmarks[k])
            c.fail(rel, what + " was refined from vertex " + std::to_string(r.landmark_vertices[k]) +
                            ", not kpts_mapping.npy's landmark " + std::to_string(landmarks[k]));
          if (p.face == -1) continue;
          if (p.face < 0 || (F0.size() && (p.face >= F0.rows() || p.vertices[0] != F0(p.face, 0) ||
                                           p.vertices[1] != F0(p.face, 1) || p.vertices[2] != F0(p.face, 2))))
            c.fail(rel, what + " is not on face " + std::to_string(p.face) + " of the means");
          const double sum = p.weights[0] + p.weights[1] + p.weights[2];
          if (!(p.weights[0] >= 0 && p.weights[1] >= 0 && p.weights[2] >= 0 && std::abs(sum - 1) <= 1e-9))
            c.fail(rel, what + " has weights that are negative or do not sum to 1");
        }
      }
    } catch (const std::exception& e) {
      c.fail(rel, std::string("unreadable (") + e.what() + ")");
    }
  }

  // Mirror map.
  Eigen::VectorXi mirror;
  if (fs::exists(dir / "mirror.npy")) {
    try {
      mirror = read_mirror_npy(dir / "mirror.npy", n);
    } catch (const Error& e) {
      c.fail("mirror.npy", e.what());
    }
  }

  // Keypoints.
  if (fs::exists(dir / "keypoints.json")) {
    try {
      const KeypointRecord r = read_keypoint_record(dir / "keypoints.json");
      std::set<std::string> names(r.names.begin(), r.names.end());
      if (names.size() != 66 || names.count(""))
        c.fail("keypoints.json", "names are not 66 distinct non-empty names");
      for (size_t k = 0; k < 66 && k < landmarks.size(); ++k)
        if (r.landmarks[k] != landmarks[k])
          c.fail("keypoints.json", "keypoint " + std::to_string(k) + "'s landmark " +
                                       std::to_string(r.landmarks[k]) + " is not kpts_mapping.npy's " +
                                       std::to_string(landmarks[k]));
      std::set<std::pair<int, int>> pairs;
      for (int k = 0; k < 66; ++k) {
        const int p = r.partner[k];
        if (p < -1 || p >= 66 || (p >= 0 && r.partner[p] != k))
          c.fail("keypoints.json", "partner of keypoint " + std::to_string(k) + " is not mutual");
        else if (p > k)
          pairs.insert({k, p});
        if (!(r.confidence[k] >= 0 && r.confidence[k] <= 1))
          c.fail("keypoints.json", "confidence of keypoint " + std::to_string(k) + " is outside [0, 1]");
      }
      std::set<std::pair<int, int>> listed;
      for (const auto& pr : r.flip_pairs) listed.insert({pr[0], pr[1]});
      if (listed != pairs) c.fail("keypoints.json", "flip_pairs do not match partner");
    } catch (const Error& e) {
      c.fail("keypoints.json", e.what());
    }
  }

  // Manifest, read as the one record build writes (pipeline/records.h): a missing key or a wrong type is
  // a failure naming the key, not a blank.
  if (fs::exists(dir / "manifest.json")) {
    rep.ours = true;
    std::optional<Manifest> read;
    try {
      read = read_manifest(dir);
    } catch (const Error& e) {
      c.fail("manifest.json", e.what());
    }
    if (read) {
      const Manifest& m = *read;
      for (const auto& [f, sha] : m.files) {
        if (!fs::exists(dir / f))
          c.fail("manifest.json", "lists '" + f + "', which is missing");
        else if (sha256_file(dir / f) != sha)
          c.fail(f, "SHA-256 differs from the manifest's");
      }
      if (n >= 0 && m.templ.vertices != n)
        c.fail("manifest.json", "template has " + std::to_string(m.templ.vertices) + " vertices, the means " +
                                    std::to_string(n));
      if (F0.size() && m.templ.faces_sha256 != faces_sha256(F0))
        c.fail("manifest.json", "template faces_sha256 differs from the means' faces");
      const MirrorRecord& mr = m.templ.mirror;
      if (mr.symmetric && !fs::exists(dir / "mirror.npy"))
        c.fail("manifest.json", "the template is symmetric but mirror.npy is missing");
      if (mr.symmetric && mirror.size() &&
          std::vector<int>(mirror.data(), mirror.data() + mirror.size()) != mr.map)
        c.fail("mirror.npy", "differs from the manifest's mirror map");
      if (m.complete) {
        if (static_cast<int>(m.clusters.size()) != rep.clusters)
          c.fail("manifest.json", std::to_string(m.clusters.size()) + " clusters listed, " +
                                      std::to_string(rep.clusters) + " means found");
        std::set<std::string> seen;
        for (const ClusterSummary& cl : m.clusters) {
          const std::string where = "manifest.json";
          const std::string k = std::to_string(cl.index);
          if (basis_rows.count(cl.index) && basis_rows[cl.index] != cl.components)
            c.fail(where, "cluster " + k + " lists " + std::to_string(cl.components) +
                              " components, its basis has " + std::to_string(basis_rows[cl.index]));
          if (cl.variance.size() != static_cast<size_t>(cl.components) ||
              cl.variance_ratio.size() != static_cast<size_t>(cl.components))
            c.fail(where, "cluster " + k + ": not one variance per component");
          for (double r : cl.variance_ratio)
            if (!(r >= 0 && r <= 1)) c.fail(where, "cluster " + k + ": a variance ratio outside [0, 1]");
          if (static_cast<int>(cl.members.size()) != cl.size)
            c.fail(where, "cluster " + k + ": size differs from its member count");
          for (const auto& mem : cl.members)
            if (!seen.insert(mem).second) c.fail(where, "car '" + mem + "' is a member of two clusters");
        }
      }
    }
  }
  return rep;
}

}  // namespace shape
