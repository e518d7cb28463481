#include "libshape/mesh/prepare_cad.h"

#include <cstdio>
#include <ctime>
#include <fstream>
#include <sstream>

#include "libshape/core/error.h"
#include "libshape/core/thread_cpu_seconds.h"

namespace shape {

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CleanReport, input_vertices, input_faces, welded_vertices,
                                   unreferenced_vertices, degenerate_faces, duplicate_faces, output_vertices,
                                   output_faces)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CloseHolesReport, loops, closed, added_faces)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(DecimateReport, input_faces, manifold_faces, non_manifold_faces,
                                   output_faces)

void to_json(nlohmann::json& j, const CadPreparation& p) {
  j = {{"frame", p.frame},
       {"clean", p.clean},
       {"close_holes", p.holes},
       {"decimate", p.decimate},
       {"cpu_seconds",
        {{"clean", p.clean_seconds}, {"frame", p.frame_seconds}, {"decimate", p.decimate_seconds}}}};
}

void from_json(const nlohmann::json& j, CadPreparation& p) {
  j.at("frame").get_to(p.frame);
  j.at("clean").get_to(p.clean);
  j.at("close_holes").get_to(p.holes);
  j.at("decimate").get_to(p.decimate);
  const nlohmann::json& t = j.at("cpu_seconds");
  t.at("clean").get_to(p.clean_seconds);
  t.at("frame").get_to(p.frame_seconds);
  t.at("decimate").get_to(p.decimate_seconds);
}

void to_json(nlohmann::json& j, const PrepareOptions& o) {
  j = {{"up", o.frame.up},         {"front", o.frame.front},      {"unit", o.frame.unit},
       {"length", o.frame.length}, {"center", o.frame.center},    {"weld_tolerance", o.weld_tolerance},
       {"max_faces", o.max_faces}, {"close_holes", o.close_holes}};
}

void from_json(const nlohmann::json& j, PrepareOptions& o) {
  j.at("up").get_to(o.frame.up);
  j.at("front").get_to(o.frame.front);
  j.at("unit").get_to(o.frame.unit);
  j.at("length").get_to(o.frame.length);
  j.at("center").get_to(o.frame.center);
  j.at("weld_tolerance").get_to(o.weld_tolerance);
  j.at("max_faces").get_to(o.max_faces);
  j.at("close_holes").get_to(o.close_holes);
}

CadPreparation prepare_cad(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const PrepareOptions& o,
                           const std::string& what, Eigen::MatrixXd& outV, Eigen::MatrixXi& outF) {
  if (o.max_faces < 0 || (o.max_faces > 0 && o.max_faces < 4))
    throw Error("'" + what + "': the face budget must be 0 (none) or at least 4, got " +
                std::to_string(o.max_faces));
  if (o.close_holes < 0 || (o.close_holes > 0 && o.close_holes < 3))
    throw Error("'" + what + "': --close-holes must be 0 (off) or at least 3 corners, got " +
                std::to_string(o.close_holes));
  CadPreparation p;
  Eigen::MatrixXd CV;
  Eigen::MatrixXi CF;
  double t = thread_cpu_seconds();
  try {
    clean_cad(V, F, o.weld_tolerance, CV, CF, p.clean);
  } catch (const Error& e) {
    throw Error("'" + what + "': " + e.what());
  }
  p.clean_seconds = thread_cpu_seconds() - t;
  const Eigen::RowVector3d extent = CV.colwise().maxCoeff() - CV.colwise().minCoeff();
  if (extent.minCoeff() < kMinThickness * extent.maxCoeff()) {
    char dims[96];
    std::snprintf(dims, sizeof dims, "%.6g × %.6g × %.6g", extent.x(), extent.y(), extent.z());
    throw Error("'" + what + "': the model is flat (its bounding box is " + dims +
                " in its own units); a conversion needs a model with three dimensions");
  }
  t = thread_cpu_seconds();
  if (o.close_holes > 0) {
    Eigen::MatrixXd HV;
    Eigen::MatrixXi HF;
    close_holes(CV, CF, o.close_holes, HV, HF, p.holes);
    CV.swap(HV);
    CF.swap(HF);
  }
  p.frame = canonical_frame(CV, CF, o.frame, what);
  p.frame_seconds = thread_cpu_seconds() - t;
  t = thread_cpu_seconds();
  if (o.max_faces > 0 && CF.rows() > o.max_faces) {
    Eigen::MatrixXd DV;
    Eigen::MatrixXi DF;
    try {
      decimate_mesh(CV, CF, o.max_faces, DV, DF, p.decimate);
    } catch (const Error& e) {
      throw Error("'" + what + "': " + e.what());
    }
    CV.swap(DV);
    CF.swap(DF);
  }
  p.decimate_seconds = thread_cpu_seconds() - t;
  apply_frame(p.frame, CV, outV);
  outF = CF;
  return p;
}

std::optional<CanonicalFrame> sidecar_frame(const std::filesystem::path& mesh) {
  std::filesystem::path side = mesh;
  side.replace_extension(".json");
  if (!std::filesystem::is_regular_file(side)) return std::nullopt;
  std::ifstream in(side);
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
  if (j.is_discarded()) throw Error("'" + side.string() + "': sidecar is not valid JSON");
  if (!j.is_object() || !j.contains("preparation")) return std::nullopt;
  if (!j["preparation"].is_object() || !j["preparation"].contains("frame"))
    throw Error("'" + side.string() + "': sidecar's preparation has no frame");
  return canonical_frame_from_json(j["preparation"]["frame"], side.string());
}

}  // namespace shape
