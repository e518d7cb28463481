#include "libshape/pipeline/records.h"

#include <fstream>
#include <sstream>

#include "libshape/core/car_keypoints.h"
#include "libshape/eval/mesh_quality.h"
#include "libshape/mesh/mesh_info.h"

namespace shape {

ConversionRecord make_conversion_record(const std::string& input, const std::string& output,
                                        const PrepareOptions& prepare, const CadPreparation& preparation,
                                        const DeformOptions& options, const DeformResult& r,
                                        const Eigen::MatrixXd& templV) {
  ConversionRecord c;
  c.input = input;
  c.output = output;
  c.prepare = prepare;
  c.preparation = preparation;
  c.parameters = options;
  c.normalization = {
      {r.center.x(), r.center.y(), r.center.z()},
      r.scale,
      "normalized = (canonical - center) * scale, canonical = the CAD under preparation.frame; "
      "the .obj is in the canonical frame, metres"};
  c.losses = {r.iou_loss, r.laplacian_loss, r.flatten_loss, r.surface_loss, r.total_loss};
  c.surface_faces = r.surface_faces;
  c.iterations = r.iterations;
  c.stage_iou = r.stage_iou;
  c.stage_steps = r.stage_steps;
  c.thin_parts = r.thin_parts;
  c.runs = r.runs;
  c.symmetry_dropped = r.symmetry_dropped;
  c.seconds = r.seconds;
  c.cpu_seconds = r.cpu_seconds;
  const MeshInfo info = mesh_info(r.V, r.F);
  c.quality = {r.train_iou,
               info.closed,
               info.genus,
               count_flipped_faces(templV, r.V, r.F),
               count_self_intersections(r.V, r.F),
               r.cad_mirror_iou,
               r.flipped_before_repair,
               r.repair_steps,
               r.local_repair,
               r.mirror_plane,
               r.untangle,
               r.polish};
  return c;
}

BundleFormat bundle_format(int top) {
  BundleFormat f;
  f.units = "metres";
  f.axes = {"width, +x the car's right", "height, pointing down (roof at -y)", "length, front at +z"};
  f.scale = 1.0;
  f.blend =
      "V = sum_k p_k (mean_k + c_k B_k); B_k = pca_components/new_merge_{k}_components.npy reshaped (n_k, "
      "3n), "
      "rows orthonormal";
  f.kpts_mapping.shape = {kNumCarKeypoints, top, 2};
  f.kpts_mapping.meaning =
      "per ApolloCar3D keypoint k (annotation order, names in keypoints.json): its best candidate vertices "
      "by "
      "votes, best first, as (vertex id, votes); landmark = [k, 0, 0]; (-1, 0) pads a keypoint with fewer "
      "candidates";
  f.mirror = "mirror.npy: int64 (n,), vertex i's mirror image about the plane x = 0 is mirror[i]";
  f.keypoints = "keypoints.json: names, flip pairs, confidence per landmark";
  f.surface_points =
      "kpts_mapping/surface_points.json (voted tables only): per keypoint k a template face and barycentric "
      "weights, landmark = sum_c weights[c] * V[vertices[c]], refined from the vertex [k, 0, 0]; the runtime "
      "uses it when asked for surface-point landmarks";
  return f;
}

void to_json(nlohmann::json& j, const CarLoo& l) {
  j = {{"divide_conquer_mm", number_or_null(l.divide_conquer_mm)},
       {"single_pca_mm", number_or_null(l.single_pca_mm)},
       {"retrieval_mm", number_or_null(l.retrieval_mm)}};
}

void from_json(const nlohmann::json& j, CarLoo& l) {
  l.divide_conquer_mm = number_or_nan(j.at("divide_conquer_mm"));
  l.single_pca_mm = number_or_nan(j.at("single_pca_mm"));
  l.retrieval_mm = number_or_nan(j.at("retrieval_mm"));
}

void to_json(nlohmann::json& j, const ClusterSummary& c) {
  j = {{"index", c.index},
       {"size", c.size},
       {"members", c.members},
       {"components", c.components},
       {"variance", c.variance},
       {"variance_ratio", c.variance_ratio},
       {"loo_mm", number_or_null(c.loo_mm)}};
}

void from_json(const nlohmann::json& j, ClusterSummary& c) {
  j.at("index").get_to(c.index);
  j.at("size").get_to(c.size);
  j.at("members").get_to(c.members);
  j.at("components").get_to(c.components);
  j.at("variance").get_to(c.variance);
  j.at("variance_ratio").get_to(c.variance_ratio);
  c.loo_mm = number_or_nan(j.at("loo_mm"));
}

void to_json(nlohmann::json& j, const Manifest& m) {
  j = {{"tool", m.tool},
       {"version", m.version},
       {"created", m.created},
       {"complete", m.complete},
       {"format", m.format},
       {"template", m.templ},
       {"inputs", m.inputs},
       {"params", m.params},
       {"cars", m.cars},
       {"clusters", m.clusters},
       {"landmarks", m.landmarks},
       {"landmarks_transfer", m.landmarks_transfer},
       {"landmarks_keypoints3d", m.landmarks_keypoints3d},
       {"keypoints", m.keypoints},
       {"files", m.files},
       {"timings", m.timings},
       {"run", m.run},
       {"shard", m.shard},
       {"runtime", m.runtime}};
}

void from_json(const nlohmann::json& j, Manifest& m) {
  j.at("tool").get_to(m.tool);
  j.at("version").get_to(m.version);
  j.at("created").get_to(m.created);
  j.at("complete").get_to(m.complete);
  j.at("format").get_to(m.format);
  j.at("template").get_to(m.templ);
  j.at("inputs").get_to(m.inputs);
  j.at("params").get_to(m.params);
  j.at("cars").get_to(m.cars);
  j.at("clusters").get_to(m.clusters);
  j.at("landmarks").get_to(m.landmarks);
  j.at("landmarks_transfer").get_to(m.landmarks_transfer);
  j.at("landmarks_keypoints3d").get_to(m.landmarks_keypoints3d);
  j.at("keypoints").get_to(m.keypoints);
  j.at("files").get_to(m.files);
  j.at("timings").get_to(m.timings);
  j.at("run").get_to(m.run);
  j.at("shard").get_to(m.shard);
  j.at("runtime").get_to(m.runtime);
}

Manifest read_manifest(const std::filesystem::path& bundle) {
  const std::filesystem::path path = bundle / "manifest.json";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("'" + path.string() + "': no manifest (is this a bundle written by shapekit build?)");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_json_record<Manifest>(text.str(), path, "build manifest");
}

}  // namespace shape
