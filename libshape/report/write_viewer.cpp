#include "libshape/report/write_viewer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>

#include "libshape/core/error.h"
#include "libshape/eval/evaluate_conversion.h"
#include "libshape/eval/mesh_quality.h"
#include "libshape/eval/point_mesh_distance.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/read_mesh.h"
#include "libshape/landmarks/kpts_mapping.h"
#include "libshape/mesh/outer_surface.h"
#include "libshape/pca/top_components.h"
#include "libshape/report/viewer_assets.h"
#include "libshape/report/viewer_index.h"
#include "libshape/template/load_template.h"

namespace shape {

namespace fs = std::filesystem;

namespace {

const char* const kOrbitControls = "examples/js/controls/OrbitControls.js";
// Debian's copyright file of libjs-three, beside the library's folder in the usual layout.
const char* const kThreeCopyright = "/usr/share/doc/libjs-three/copyright";

std::string base64(const std::string& bytes) {
  static const char* tbl = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t left = bytes.size() - i;
    const std::uint32_t b0 = static_cast<unsigned char>(bytes[i]);
    const std::uint32_t b1 = left > 1 ? static_cast<unsigned char>(bytes[i + 1]) : 0;
    const std::uint32_t b2 = left > 2 ? static_cast<unsigned char>(bytes[i + 2]) : 0;
    const std::uint32_t w = (b0 << 16) | (b1 << 8) | b2;
    out += tbl[(w >> 18) & 63];
    out += tbl[(w >> 12) & 63];
    out += left > 1 ? tbl[(w >> 6) & 63] : '=';
    out += left > 2 ? tbl[w & 63] : '=';
  }
  return out;
}

void put_u32(std::string& s, std::uint32_t u) {
  for (int b = 0; b < 4; ++b) s += static_cast<char>((u >> (8 * b)) & 0xff);  // little-endian
}

// Rows of M (vertex-major x, y, z, ...) as little-endian float32, base64.
std::string f32(const Eigen::MatrixXd& M) {
  std::string s;
  s.reserve(static_cast<std::size_t>(M.size()) * 4);
  for (Eigen::Index i = 0; i < M.rows(); ++i)
    for (Eigen::Index j = 0; j < M.cols(); ++j) {
      const float f = static_cast<float>(M(i, j));
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      put_u32(s, u);
    }
  return base64(s);
}

std::string u32(const std::vector<int>& v) {
  std::string s;
  for (int x : v) put_u32(s, static_cast<std::uint32_t>(x));
  return base64(s);
}

std::string u32(const Eigen::MatrixXi& F) {
  std::vector<int> v;
  for (Eigen::Index i = 0; i < F.rows(); ++i)
    for (Eigen::Index j = 0; j < F.cols(); ++j) v.push_back(F(i, j));
  return u32(v);
}

// A data file: a script that hands `value` to the page.
void write_data(const fs::path& path, const std::string& key, const nlohmann::json& value) {
  write_text_atomically(path, "SK.receive(" + nlohmann::json(key).dump() + ", " + value.dump() + ");\n");
}

std::string read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("'" + path.string() + "': cannot read");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T, typename F>
double field_or_nan(const std::optional<T>& record, F field) {
  return record ? static_cast<double>(field(*record)) : std::numeric_limits<double>::quiet_NaN();
}

// One car's data file: its mesh, what is wrong with its faces, and (with its CAD) the distance of each
// vertex to the CAD's outer surface as the evaluation defines it, and the CAD itself. `counts` receives
// the number of flipped faces and of self-intersecting pairs (absent where the mesh is not a manifold).
nlohmann::json car_data(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV,
                        const fs::path& cad, const EvalOptions& eval,
                        std::array<std::optional<long long>, 2>& counts) {
  nlohmann::json d;
  d["V"] = f32(V);
  const std::vector<int> flipped = flipped_faces(templV, V, F);
  d["flipped"] = u32(flipped);
  counts = {static_cast<long long>(flipped.size()), std::nullopt};
  try {
    std::vector<int> faces;
    const auto pairs = self_intersecting_pairs(V, F);
    counts[1] = static_cast<long long>(pairs.size());
    for (const auto& p : pairs) faces.insert(faces.end(), p.begin(), p.end());
    std::sort(faces.begin(), faces.end());
    faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
    d["self_intersecting"] = u32(faces);
  } catch (const Error&) {
    d["self_intersecting"] = nullptr;  // not a manifold surface mesh: the test is undefined
  }
  d["distance"] = nullptr;
  d["cad"] = nullptr;
  if (!fs::is_regular_file(cad)) return d;
  Eigen::MatrixXd cadV;
  Eigen::MatrixXi cadF;
  read_mesh(cad, cadV, cadF);
  const CadFraming framing = cad_framing(cadV, cadF);
  const OuterSurface outer =
      outer_surface(cadV, cadF, cameras_around(framing, eval.visibility_views, eval), eval.visibility_resolution,
                    eval.cad_candidates, eval.seed, eval.depth_tolerance * framing.radius);
  const Eigen::VectorXd dist = point_mesh_distances(V, cadV, cadF, outer.face_seen);
  d["distance"] = f32(dist);
  std::vector<int> outer_faces;
  for (std::size_t f = 0; f < outer.face_seen.size(); ++f)
    if (outer.face_seen[f]) outer_faces.push_back(static_cast<int>(f));
  d["cad"] = {{"V", f32(cadV)}, {"F", u32(cadF)}, {"outer_faces", u32(outer_faces)},
              {"vertices", cadV.rows()}, {"faces", cadF.rows()}};
  return d;
}

}  // namespace

fs::path find_three_js(const fs::path& three_dir) {
  fs::path dir = three_dir;
  if (dir.empty()) {
    const char* env = std::getenv("SHAPEKIT_THREE_DIR");
    dir = env && *env ? fs::path(env) : fs::path(SHAPEKIT_THREE_DIR_DEFAULT);
  }
  for (const fs::path& f : {dir / "three.min.js", dir / kOrbitControls})
    if (!fs::is_regular_file(f))
      throw Error("'" + f.string() +
                  "': three.js not found (install Debian's libjs-three, or set SHAPEKIT_THREE_DIR to a folder "
                  "holding three.min.js and " + kOrbitControls + ")");
  return dir;
}

ViewerSummary write_viewer(const fs::path& bundle, const Manifest& m, const ShapeBasis& basis,
                           const std::vector<std::string>& problems, const fs::path& out,
                           const ViewerOptions& options) {
  if (!m.landmarks)
    throw Error("'" + (bundle / "manifest.json").string() + "': no landmarks (an incomplete bundle)");
  ViewerSummary summary;
  summary.three_dir = find_three_js(options.three_dir);
  const fs::path assets = out / "viewer", data = out / "data";
  write_text_atomically(out / "viewer.html", generated::kViewerHtml);
  write_text_atomically(assets / "viewer.js", generated::kViewerJs);
  write_text_atomically(assets / "viewer.css", generated::kViewerCss);
  write_text_atomically(assets / "three.min.js", read_bytes(summary.three_dir / "three.min.js"));
  write_text_atomically(assets / "OrbitControls.js", read_bytes(summary.three_dir / kOrbitControls));
  if (fs::is_regular_file(kThreeCopyright))
    write_text_atomically(assets / "three-copyright", read_bytes(kThreeCopyright));

  const int n = basis.num_vertices(), K = basis.num_clusters();
  const Eigen::MatrixXi& F = basis.faces();
  const RowMatrixXd& S = basis.stacked();

  // Clusters: the mean and basis files, the figures in the index.
  ViewerIndex index;
  std::map<std::string, int> car_index;
  const std::vector<CarRecord>& cars = m.cars;
  for (std::size_t i = 0; i < cars.size(); ++i) car_index[cars[i].name] = static_cast<int>(i);
  for (int k = 0; k < K; ++k) {
    const ClusterSummary& c = m.clusters.at(k);
    const int nk = basis.components(k);
    Eigen::MatrixXd mean = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
        S.row(k).data(), n, 3);
    Eigen::MatrixXd B = S.middleRows(K + basis.component_offset(k), nk);
    write_data(data / ("cluster_" + std::to_string(k) + ".js"), "cluster/" + std::to_string(k),
               {{"mean", f32(mean)}, {"basis", f32(B)}, {"components", nk}});
    ViewerCluster vc;
    vc.index = k;
    vc.components = nk;
    for (int i = 0; i < nk; ++i) vc.sigma.push_back(std::sqrt(std::max(0.0, c.variance.at(i))));
    for (const std::string& name : c.members) vc.members.push_back(car_index.at(name));
    vc.variance_ratio = c.variance_ratio;
    vc.loo_mm = c.loo_mm;
    index.clusters.push_back(vc);
  }

  // Cars: figures, data files, and the overview's coordinates (PCA of all converted meshes).
  Eigen::MatrixXd templV;
  Eigen::MatrixXi templF;
  const std::string& templ_path = m.templ.path;
  load_template(templ_path == "(default)" ? fs::path() : fs::path(templ_path), templV, templF);
  if (templV.rows() != n)
    throw Error("'" + templ_path + "': the template has " + std::to_string(templV.rows()) +
                " vertices, the bundle " + std::to_string(n));
  EvalOptions eval = m.params.eval;
  if (options.outer_views < 0 || options.outer_resolution < 0)
    throw Error("viewer: outer_views and outer_resolution must be 0 (the evaluation's) or positive");
  if (options.outer_views) eval.visibility_views = options.outer_views;
  if (options.outer_resolution) eval.visibility_resolution = options.outer_resolution;
  ViewerCars& vcars = index.cars;
  Eigen::MatrixXd X(static_cast<Eigen::Index>(cars.size()), 3 * n);  // rows: the cars with a mesh
  std::vector<int> with_mesh;
  for (std::size_t i = 0; i < cars.size(); ++i) {
    const CarRecord& car = cars[i];
    vcars.name.push_back(car.name);
    vcars.cluster.push_back(car.cluster);
    vcars.iou.push_back(field_or_nan(car.evaluation, [](const ShapeEval& e) { return e.iou; }));
    vcars.chamfer_mm.push_back(field_or_nan(car.evaluation, [](const ShapeEval& e) { return 1000 * e.chamfer; }));
    vcars.loo_mm.push_back(field_or_nan(car.loo, [](const CarLoo& l) { return l.divide_conquer_mm; }));
    const std::string& mesh = car.mesh;
    const bool present =
        car.status == CarStatus::Converted && !mesh.empty() && fs::is_regular_file(bundle / mesh);
    vcars.file.push_back(present);
    if (!present) {
      vcars.flipped_faces.emplace_back();
      vcars.self_intersections.emplace_back();
      continue;
    }
    Eigen::MatrixXd V;
    Eigen::MatrixXi Fi;
    read_mesh(bundle / mesh, V, Fi);
    if (V.rows() != n)
      throw Error("'" + (bundle / mesh).string() + "': " + std::to_string(V.rows()) +
                  " vertices, the bundle's template " + std::to_string(n));
    const fs::path cad = car.cad;
    std::array<std::optional<long long>, 2> counts;
    write_data(data / ("car_" + std::to_string(i) + ".js"), "car/" + std::to_string(i),
               car_data(V, F, templV, cad, eval, counts));
    vcars.flipped_faces.push_back(counts[0]);
    vcars.self_intersections.push_back(counts[1]);
    X.row(static_cast<Eigen::Index>(with_mesh.size())) =
        Eigen::Map<const Eigen::RowVectorXd>(Eigen::MatrixXd(V.transpose()).data(), 3 * n);
    ++summary.car_files;
    summary.cars_with_cad += fs::is_regular_file(cad);
    with_mesh.push_back(static_cast<int>(i));
  }
  X.conservativeResize(static_cast<Eigen::Index>(with_mesh.size()), 3 * n);
  Eigen::MatrixXd coords;
  if (!with_mesh.empty()) {
    const PcaModel pca = fit_pca_top(X, 2);
    coords = Eigen::MatrixXd::Zero(X.rows(), 2);
    if (pca.size() > 0) coords.leftCols(pca.size()) = pca.project(X);
    for (int c = 0; c < pca.size(); ++c) index.overview.variance_ratio.push_back(pca.variance_ratio(c));
  }
  std::vector<std::array<double, 2>> point(cars.size(), {std::nan(""), std::nan("")});
  for (std::size_t r = 0; r < with_mesh.size(); ++r)
    point[with_mesh[r]] = {coords(static_cast<Eigen::Index>(r), 0), coords(static_cast<Eigen::Index>(r), 1)};
  for (const auto& p : point) vcars.xy.insert(vcars.xy.end(), p.begin(), p.end());

  // Keypoints: names, pairs, confidence (keypoints.json through the basis), the vote table.
  const auto table = read_kpts_mapping(bundle / "kpts_mapping" / "kpts_mapping.npy");
  ViewerKeypoints& kp = index.keypoints;
  for (const auto& cands : table) {
    std::vector<std::array<long long, 2>> t;
    for (const auto& c : cands) t.push_back({c.vertex, c.votes});
    kp.top.push_back(t);
  }
  for (const LandmarkKeypoint& k : m.landmarks->keypoints) {
    kp.votes.push_back(k.votes);
    kp.margin.push_back(k.margin);
    kp.cars_labelled.push_back(k.cars_labelled);
  }
  const Eigen::VectorXd& conf = basis.landmark_confidence();
  kp.confidence.assign(conf.data(), conf.data() + conf.size());
  const Eigen::VectorXi& ids = basis.landmark_ids();
  kp.landmark.assign(ids.data(), ids.data() + ids.size());
  kp.names = basis.keypoint_names();
  kp.flip_pairs = basis.flip_pairs();

  index.bundle = fs::absolute(bundle).lexically_normal().string();
  index.version = m.version;
  index.created = m.created;
  index.frame = "CAD frame: x width, y height (pointing down), z length; metres. Shown upright: rotated by pi about z";
  index.vertices = n;
  index.faces = u32(F);
  index.overview.method =
      "PCA of all converted meshes (vertex coordinates, metres): first two coordinates";
  index.problems = problems;
  write_data(data / "index.js", "index", index);
  return summary;
}

}  // namespace shape
