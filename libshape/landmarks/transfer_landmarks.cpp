#include "libshape/landmarks/transfer_landmarks.h"

#include <cmath>
#include <fstream>
#include <iterator>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/io/read_mesh.h"
#include "libshape/landmarks/kpts_mapping.h"
#include "libshape/landmarks/landmarks_record.h"
#include "libshape/pipeline/validate_bundle.h"

namespace shape {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::MatrixXd vertex_normals(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a).transpose();  // twice the area, outward
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n;
  }
  N.rowwise().normalize();
  return N;
}

Eigen::MatrixXd box_normalised(const Eigen::MatrixXd& V) {
  const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  const Eigen::RowVector3d centre = 0.5 * (lo + hi), extent = (hi - lo).cwiseMax(1e-12);
  return (V.rowwise() - centre).array().rowwise() / extent.array();
}

}  // namespace

void bundle_average_mesh(const fs::path& bundle, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  const fs::path dir = bundle / "merge_mean_car_shape";
  if (!fs::is_directory(dir)) throw Error("'" + dir.string() + "': no mean shapes");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".obj") files.push_back(e.path());
  if (files.empty()) throw Error("'" + dir.string() + "': no mean shapes");
  std::sort(files.begin(), files.end());
  for (size_t i = 0; i < files.size(); ++i) {
    Eigen::MatrixXd Vi;
    Eigen::MatrixXi Fi;
    read_mesh(files[i], Vi, Fi);
    if (i == 0) {
      V = Vi / static_cast<double>(files.size());
      F = Fi;
    } else if (Vi.rows() != V.rows()) {
      throw Error("'" + files[i].string() + "': vertex count differs from the other mean shapes");
    } else {
      V += Vi / static_cast<double>(files.size());
    }
  }
}

LandmarkTransfer transfer_landmarks(const fs::path& source, const std::vector<Eigen::MatrixXd>& target_meshes,
                                    const Eigen::MatrixXi& target_F, const Eigen::VectorXi& mirror) {
  if (target_meshes.empty()) throw Error("landmark transfer: no target meshes");
  LandmarkTransfer t;
  Eigen::MatrixXd SV;
  Eigen::MatrixXi SF;
  bundle_average_mesh(source, SV, SF);
  t.source_faces_sha256 = faces_sha256(SF);
  if (fs::exists(source / "manifest.json")) {
    std::ifstream in(source / "manifest.json");
    const nlohmann::json m = nlohmann::json::parse(in, nullptr, false);
    if (m.is_object() && m.contains("template") && m["template"].contains("faces_sha256"))
      t.source_faces_sha256 = m["template"]["faces_sha256"].get<std::string>();
  }
  const std::string target_sha = faces_sha256(target_F);
  if (t.source_faces_sha256 != target_sha)
    throw Error("'" + source.string() + "': its template faces (sha256 " +
                t.source_faces_sha256.substr(0, 12) + "…) differ from this build's (" +
                target_sha.substr(0, 12) + "…): its vertex ids would not name the same points here");
  const Eigen::Index n = target_meshes[0].rows();
  if (SV.rows() != n)
    throw Error("'" + source.string() + "': " + std::to_string(SV.rows()) + " vertices, the target has " +
                std::to_string(n));

  t.table = read_kpts_mapping(source / "kpts_mapping" / "kpts_mapping.npy");
  const std::vector<int> landmarks = kpts_mapping_landmarks(t.table);
  const int K = static_cast<int>(landmarks.size());
  const fs::path sp_file = source / "kpts_mapping" / "surface_points.json";
  if (fs::exists(sp_file)) {
    const std::string where = "'" + sp_file.string() + "': ";
    std::ifstream in(sp_file, std::ios::binary);
    t.surface_points_json.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    SurfacePointsRecord r;
    try {
      r = nlohmann::json::parse(t.surface_points_json).get<SurfacePointsRecord>();
    } catch (const nlohmann::json::exception& e) {
      throw Error(where + "not a surface-points record (" + e.what() + ")");
    }
    if (r.vertex_count != n || r.face_count != target_F.rows() || r.faces_sha256 != target_sha)
      throw Error(where + "made for " + std::to_string(r.vertex_count) + " vertices, " +
                  std::to_string(r.face_count) + " faces (sha256 " + r.faces_sha256.substr(0, 12) +
                  "…), not this build's template");
    if (r.landmark_vertices != landmarks || r.points.size() != landmarks.size())
      throw Error(where + "its points or landmark_vertices do not match the table's landmarks");
  }
  std::vector<double> src_conf(K, 0.0);
  std::vector<std::string> names;
  std::string names_source = "data/apollocar3d_keypoints.json";
  if (fs::exists(source / "keypoints.json")) {
    const KeypointRecord r = read_keypoint_record(source / "keypoints.json");
    src_conf = r.confidence;
    names = r.names;
    names_source = r.names_source;
  } else {
    names = apollocar3d_keypoint_names();
    for (int k = 0; k < K; ++k) {
      double all = 0;
      for (const auto& c : t.table[k]) all += static_cast<double>(c.votes);
      src_conf[k] = all > 0 ? static_cast<double>(t.table[k][0].votes) / all : 0.0;
    }
  }

  Eigen::MatrixXd TV = Eigen::MatrixXd::Zero(n, 3);
  for (const auto& V : target_meshes) TV += V / static_cast<double>(target_meshes.size());
  const Eigen::MatrixXd sp = box_normalised(SV), tp = box_normalised(TV);
  const Eigen::MatrixXd sn = vertex_normals(SV, SF), tn = vertex_normals(TV, target_F);

  KeypointRecord& r = t.record;
  r.source = "transfer";
  r.names = names;
  r.names_source = names_source;
  r.landmarks = landmarks;
  for (int k = 0; k < K; ++k) {
    const int v = landmarks[k];
    const double shift = (sp.row(v) - tp.row(v)).norm();
    const double c = std::clamp(sn.row(v).dot(tn.row(v)), -1.0, 1.0);
    const double agree = std::max(0.0, c) * std::exp(-shift / 0.05);
    t.source_confidence.push_back(src_conf[k]);
    t.position_shift.push_back(shift);
    t.normal_angle_deg.push_back(std::acos(c) * 180.0 / kPi);
    t.agreement.push_back(agree);
    r.confidence.push_back(src_conf[k] * agree);
  }
  set_flip_pairs(r, derive_flip_pairs(target_meshes, t.table, mirror));
  r.details = {{"transferred_from", fs::absolute(source).lexically_normal().string()},
               {"source_faces_sha256", t.source_faces_sha256},
               {"source_confidence", t.source_confidence},
               {"position_shift", t.position_shift},
               {"normal_angle_deg", t.normal_angle_deg},
               {"agreement", t.agreement},
               {"confidence_rule",
                "source confidence x max(0, cos normal angle) x exp(-|normalised position shift| / 0.05), on "
                "the two sets' average meshes"}};
  return t;
}

}  // namespace shape
