#include "libshape/pipeline/build_bundle.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <functional>
#include <limits>
#include <map>
#include <set>

#include "libshape/cluster/mesh_set.h"
#include "libshape/core/error.h"
#include "libshape/core/version.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/car_models.h"
#include "libshape/io/check_writable.h"
#include "libshape/io/mesh_files.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/landmarks/keypoint_semantics.h"
#include "libshape/landmarks/keypoints3d.h"
#include "libshape/landmarks/kpts_mapping.h"
#include "libshape/landmarks/landmark_job.h"
#include "libshape/landmarks/transfer_landmarks.h"
#include "libshape/mesh/sagittal_plane.h"
#include "libshape/pca/shape_space.h"
#include "libshape/pipeline/sha256.h"
#include "libshape/pipeline/step_cache.h"
#include "libshape/pipeline/validate_bundle.h"
#include "libshape/runtime/shape_basis.h"
#include "libshape/template/load_template.h"
#include "libshape/template/mirror_record.h"

namespace shape {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// GSNet's release stores its meshes at 0.35 of the CAD's metres.
constexpr double kGsnetScale = 0.35;

struct Car {
  CarModel model;
  fs::path cad;
  std::string cad_sha;
};

// The CAD file of each model: the mesh file of cad_dir (io/mesh_files.h) whose stem is NAME.
std::vector<Car> find_cars(const fs::path& cad_dir, const std::vector<CarModel>& models) {
  if (!fs::is_directory(cad_dir)) throw Error("'" + cad_dir.string() + "': CAD folder not found");
  std::map<std::string, fs::path> by_stem;
  for (const fs::path& p : list_mesh_files({cad_dir})) by_stem.emplace(p.stem().string(), p);
  std::vector<Car> cars;
  for (const auto& m : models) {
    auto it = by_stem.find(m.name);
    if (it == by_stem.end())
      throw Error("'" + cad_dir.string() + "': no CAD file for model " + std::to_string(m.id) + " '" +
                  m.name + "'");
    cars.push_back({m, it->second, ""});
  }
  return cars;
}

std::string template_hash(const fs::path& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  if (!path.empty()) return sha256_file(path);
  std::string bytes(reinterpret_cast<const char*>(V.data()), sizeof(double) * V.size());
  bytes.append(reinterpret_cast<const char*>(F.data()), sizeof(int) * F.size());
  return sha256_hex(bytes);
}

std::string absolute_path(const fs::path& p) { return fs::absolute(p).lexically_normal().string(); }

InputFile input_entry(const fs::path& p) { return {absolute_path(p), sha256_file(p)}; }

std::vector<std::string> files_under(const fs::path& root, const std::string& sub) {
  std::vector<std::string> out;
  if (!fs::is_directory(root / sub)) return out;
  for (const auto& e : fs::directory_iterator(root / sub))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.')
      out.push_back(sub + "/" + e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string iso_time_utc() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

enum class Source { Computed, Reused, Imported };

// Everything the steps share: the options, the caches, this run's cars and the manifest being filled in.
struct Build {
  const BuildOptions& opt;
  ProgressLog& log;
  StepCache cache;
  std::vector<StepCache> shards;
  // Which shards to look in for a car: those whose manifest lists it, and those without a readable
  // manifest (a killed shard run), which are tried for every car.
  std::map<std::string, std::vector<size_t>> shards_of_car;
  std::vector<size_t> unlisted_shards;
  std::map<std::string, std::string> shard_errors;  // car → the failure a shard's manifest records
  std::vector<CarModel> models;
  std::vector<Car> cars;  // this run's (a shard's slice), in car_models.csv order
  Eigen::MatrixXd TV;
  Eigen::MatrixXi TF;
  MirrorMap mirror;
  std::string templ_sha, version = SHAPEKIT_VERSION;
  Manifest manifest;
  std::vector<std::string> bundle_files;
  Clock::time_point t_start = Clock::now();

  Build(const BuildOptions& o, ProgressLog& l) : opt(o), log(l), cache(o.out) {}

  // The record of a cached step: reused when done, else imported from a shard (for one car's step, only
  // from the shards that may hold `car`), else computed and stamped. A stamp whose record does not read as
  // T (an older tool's) counts as not done. Sets `how`.
  template <typename T>
  T run_cached(const std::string& step, const std::string& key,
               const std::function<std::pair<std::vector<std::string>, T>()>& compute, Source& how,
               const std::string& car = "") const {
    auto typed = [](const std::optional<nlohmann::json>& j) -> std::optional<T> {
      if (!j) return std::nullopt;
      try {
        return j->get<T>();
      } catch (const std::exception&) {
        return std::nullopt;
      }
    };
    if (auto r = typed(cache.done(step, key))) {
      how = Source::Reused;
      return *r;
    }
    std::vector<size_t> candidates;
    if (car.empty()) {
      for (size_t i = 0; i < shards.size(); ++i) candidates.push_back(i);
    } else {
      if (auto it = shards_of_car.find(car); it != shards_of_car.end()) candidates = it->second;
      candidates.insert(candidates.end(), unlisted_shards.begin(), unlisted_shards.end());
    }
    for (size_t i : candidates)
      if (typed(shards[i].done(step, key)) && cache.import_from(shards[i], step, key))
        if (auto r = typed(cache.done(step, key))) {
          how = Source::Imported;
          return *r;
        }
    how = Source::Computed;
    auto [outputs, record] = compute();
    cache.mark_done(step, key, outputs, nlohmann::json(record));
    return record;
  }
};

void prepare(Build& b) {
  const BuildOptions& opt = b.opt;
  b.models = read_car_models(opt.models);
  std::vector<Car> all_cars = find_cars(opt.cad_dir, b.models);
  if (opt.shard_count == 1 && opt.cluster.k > static_cast<int>(all_cars.size()))
    throw Error("--clusters " + std::to_string(opt.cluster.k) + ": more clusters than the " +
                std::to_string(all_cars.size()) + " cars of '" + opt.models.string() + "'");
  load_template(opt.template_path, b.TV, b.TF);
  b.templ_sha = template_hash(opt.template_path, b.TV, b.TF);
  for (size_t i = 0; i < all_cars.size(); ++i)
    if (static_cast<int>(i % opt.shard_count) == opt.shard_index) {
      all_cars[i].cad_sha = sha256_file(all_cars[i].cad);
      b.cars.push_back(all_cars[i]);
    }

  for (const auto& dir : opt.from_shards) {
    const size_t i = b.shards.size();
    b.shards.emplace_back(dir);
    try {
      for (const CarRecord& c : read_manifest(dir).cars) {
        b.shards_of_car[c.name].push_back(i);
        if (c.status == CarStatus::Failed)
          b.shard_errors[c.name] = "shard '" + dir.string() + "': " + c.error;
      }
    } catch (const std::exception&) {
      b.unlisted_shards.push_back(i);
    }
  }
  Manifest& m = b.manifest;
  m.version = b.version;
  m.created = iso_time_utc();
  m.format = bundle_format(opt.vote.top);
  // The template's mirror map: mirror.npy and the manifest's record (which says why when there is none).
  b.mirror = mirror_map(b.TV, b.TF);
  m.templ = {opt.template_path.empty() ? "(default)" : opt.template_path.string(),
             b.templ_sha,
             b.TV.rows(),
             b.TF.rows(),
             faces_sha256(b.TF),
             make_mirror_record(b.mirror, b.mirror.symmetric() ? "mirror.npy" : "")};
  m.inputs.cad_dir = absolute_path(opt.cad_dir);
  m.inputs.models = input_entry(opt.models);
  if (!opt.gsnet.empty()) m.inputs.gsnet = absolute_path(opt.gsnet);
  m.params.prepare = opt.prepare;
  m.params.deform = opt.deform;
  m.params.eval = opt.eval;
  m.run.cars = static_cast<int>(b.cars.size());
  for (const auto& c : b.cars) {
    CarRecord r;
    r.id = c.model.id;
    r.name = c.model.name;
    r.category = c.model.category;
    r.cad = absolute_path(c.cad);
    r.cad_sha256 = c.cad_sha;
    m.cars.push_back(r);
  }
}

// Why an import-only build has no `step` result for `car`: the failure its shard recorded, else that no
// shard holds it.
std::string not_in_shards(const Build& b, const Car& car, const std::string& step) {
  const auto it = b.shard_errors.find(car.model.name);
  return it != b.shard_errors.end() ? "not imported, " + it->second
                                    : "no shard holds a finished " + step + " of '" + car.model.name +
                                          "' (its job did not finish: see the job's log)";
}

// One car's conversion (cached): converted/NAME.obj and its record.
ConversionRecord convert_car(const Build& b, const Car& car, Source& how) {
  const std::string rel = "converted/" + car.model.name + ".obj";
  return b.run_cached<ConversionRecord>(
      "convert/" + car.model.name, conversion_key(car.cad_sha, b.templ_sha, b.opt.prepare, b.opt.deform),
      [&] {
        if (b.opt.import_only) throw Error(not_in_shards(b, car, "conversion"));
        Eigen::MatrixXd rawV, V;
        Eigen::MatrixXi rawF, F;
        read_mesh(car.cad, rawV, rawF);
        const CadPreparation prep = prepare_cad(rawV, rawF, b.opt.prepare, car.cad.string(), V, F);
        b.log.note(car.model.name + ": frame: " + describe(prep.frame));
        const DeformResult r = deform_to_template(V, F, b.TV, b.TF, b.opt.deform);
        if (r.mirror_plane) {
          const std::string warning = asymmetry_warning(*r.mirror_plane);
          if (!warning.empty()) b.log.note(car.model.name + ": " + warning);
        }
        for (const std::string& note :
             {describe_repair(r.local_repair), describe_repair(r.untangle), untangle_warning(r.untangle)})
          if (!note.empty()) b.log.note(car.model.name + ": " + note);
        write_obj(b.opt.out / rel, r.V, r.F);
        return std::make_pair(
            std::vector<std::string>{rel},
            make_conversion_record(absolute_path(car.cad), rel, b.opt.prepare, prep, b.opt.deform, r, b.TV));
      },
      how, car.model.name);
}

// One car's evaluation (cached) of `mesh` scaled by `scale` against its CAD, as step `step`, the CAD mapped
// to `frame` first where there is one (our meshes are in the canonical frame, GSNet's in the CAD's own).
ShapeEval evaluate_car(const Build& b, const Car& car, const std::string& step, const fs::path& mesh,
                       double scale, const std::optional<CanonicalFrame>& frame, Source& how) {
  const std::string key = step_key({{"step", step},
                                    {"version", b.version},
                                    {"cad", car.cad_sha},
                                    {"mesh", sha256_file(mesh)},
                                    {"scale", scale},
                                    {"frame", frame},
                                    {"eval", b.opt.eval}});
  return b.run_cached<ShapeEval>(
      step + "/" + car.model.name, key,
      [&] {
        if (b.opt.import_only) throw Error(not_in_shards(b, car, step));
        Eigen::MatrixXd cadV, V;
        Eigen::MatrixXi cadF, F;
        read_mesh(car.cad, cadV, cadF);
        if (frame) apply_frame(*frame, cadV, cadV);
        read_mesh(mesh, V, F);
        V *= scale;
        return std::make_pair(std::vector<std::string>{}, evaluate_conversion(cadV, cadF, V, F, b.opt.eval));
      },
      how, car.model.name);
}

// Runs `work` on every car of this run not yet failed, whole cars `threads` at a time, largest CAD file
// first (so that no thread is left with a long car at the end). A car whose work throws is recorded as
// failed ("<what> failed: <error>"); the others go on.
void for_each_car(Build& b, const std::string& what, const std::function<void(int)>& work) {
  const int n = static_cast<int>(b.cars.size());
  std::vector<int> order;
  std::vector<std::uintmax_t> size(n);
  for (int i = 0; i < n; ++i) {
    size[i] = fs::file_size(b.cars[i].cad);
    if (b.manifest.cars[i].status != CarStatus::Failed) order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return size[x] > size[y]; });
  const int m = static_cast<int>(order.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(b.opt.threads)
  for (int j = 0; j < m; ++j) {
    const int i = order[j];
    try {
      work(i);
    } catch (const std::exception& e) {
      CarRecord& row = b.manifest.cars[i];
      row.status = CarStatus::Failed;
      row.error = what + " failed: " + e.what();
      b.log.note("FAILED " + row.name + " (" + row.cad + "): " + row.error);
    }
  }
}

// Converts every car: converted/NAME.obj and the cars' conversion records.
void convert_step(Build& b) {
  const auto t0 = Clock::now();
  const int n = static_cast<int>(b.cars.size());
  std::vector<Source> how(n, Source::Computed);
  b.log.begin_step("convert", n, b.opt.threads);
  for_each_car(b, "conversion", [&](int i) {
    const auto ti = Clock::now();
    CarRecord& row = b.manifest.cars[i];
    row.conversion = convert_car(b, b.cars[i], how[i]);
    row.mesh = row.conversion->output;
    row.mesh_sha256 = sha256_file(b.opt.out / row.mesh);
    b.log.item(row.name, i, how[i] != Source::Computed, seconds_since(ti),
               {{"train_iou", row.conversion->quality.train_iou}});
  });
  for (int i = 0; i < n; ++i)
    if (b.manifest.cars[i].status == CarStatus::Converted)
      ++(how[i] == Source::Imported ? b.manifest.run.imported
         : how[i] == Source::Reused ? b.manifest.run.reused
                                    : b.manifest.run.computed);
  b.manifest.timings["convert_s"] = seconds_since(t0);
  b.log.end_step(b.manifest.timings["convert_s"]);
}

// Evaluates every converted car against its CAD (step "evaluate"), and GSNet's mesh of it where a release
// is given ("evaluate_gsnet"; a car the release lacks is noted, not failed).
void evaluate_step(Build& b, bool gsnet) {
  const std::string step = gsnet ? "evaluate_gsnet" : "evaluate";
  const auto t0 = Clock::now();
  const int n = static_cast<int>(b.cars.size());
  b.log.begin_step(step, n, b.opt.threads);
  for_each_car(b, gsnet ? "evaluation of GSNet's mesh" : "evaluation", [&](int i) {
    const auto ti = Clock::now();
    const Car& car = b.cars[i];
    CarRecord& row = b.manifest.cars[i];
    const fs::path mesh = gsnet ? b.opt.gsnet / "car_deform_result" / (std::to_string(car.model.id) + ".obj")
                                : b.opt.out / row.mesh;
    if (gsnet && !fs::is_regular_file(mesh)) {
      b.log.note(car.model.name + ": no mesh '" + mesh.string() + "', not evaluated");
      return;
    }
    Source how;
    const std::optional<CanonicalFrame> frame =
        gsnet ? std::nullopt : std::optional<CanonicalFrame>(row.conversion->preparation.frame);
    const ShapeEval e = evaluate_car(b, car, step, mesh, gsnet ? 1.0 / kGsnetScale : 1.0, frame, how);
    (gsnet ? row.gsnet_evaluation : row.evaluation) = e;
    b.log.item(car.model.name, i, how != Source::Computed, seconds_since(ti), {{"iou", e.iou}});
  });
  b.manifest.timings[step + "_s"] = seconds_since(t0);
  b.log.end_step(b.manifest.timings[step + "_s"]);
}

// Counts the failed cars and removes their meshes (one of an earlier run must not join the set in a failed
// car's place); lists the others' meshes as bundle files.
void settle_failures(Build& b) {
  for (CarRecord& row : b.manifest.cars) {
    if (row.status == CarStatus::Converted) {
      b.bundle_files.push_back(row.mesh);
      continue;
    }
    ++b.manifest.run.failed;
    row.mesh.clear();
    row.mesh_sha256.clear();
    std::error_code ignored;
    fs::remove(b.opt.out / ("converted/" + row.name + ".obj"), ignored);
  }
}

// Stops the build when a car failed and failures are not allowed; else says what was left out.
void check_failures(const Build& b) {
  if (b.manifest.run.failed == 0) return;
  std::string first;
  for (const auto& c : b.manifest.cars)
    if (c.status == CarStatus::Failed) {
      first = "car '" + c.name + "' (" + c.cad + "): " + c.error;
      break;
    }
  if (!b.opt.allow_failures)
    throw Error(std::to_string(b.manifest.run.failed) + " car(s) failed, first " + first +
                " (manifest.json lists them; --allow-failures builds the bundle from the others)");
  b.log.note("warning: " + std::to_string(b.manifest.run.failed) +
             " car(s) failed and are left out of the bundle, first " + first);
}

// Mesh name → content hash of every converted car (what the whole-set steps' keys depend on).
nlohmann::json mesh_hashes(const Build& b) {
  nlohmann::json hashes = nlohmann::json::object();
  for (const auto& c : b.manifest.cars)
    if (c.status == CarStatus::Converted) hashes[c.name] = c.mesh_sha256;
  return hashes;
}

// K-means over the converted meshes → clusters.json. Returns the step's key (the pca step's input).
std::string cluster_step(Build& b, MeshSet& set, Clustering& clustering) {
  const auto t0 = Clock::now();
  b.log.begin_step("cluster", 0);
  b.manifest.params.cluster = b.opt.cluster;
  set = load_mesh_set(b.opt.out / "converted");
  assign_model_ids(set, b.models);
  const std::string key = step_key({{"step", "cluster"},
                                    {"version", b.version},
                                    {"meshes", mesh_hashes(b)},
                                    {"models", b.manifest.inputs.models.sha256},
                                    {"cluster", b.opt.cluster}});
  Source how;
  b.run_cached<nlohmann::json>(
      "cluster", key,
      [&] {
        write_clusters_json(b.opt.out / "clusters.json", cluster_mesh_set(set, b.opt.cluster));
        return std::make_pair(std::vector<std::string>{"clusters.json"}, nlohmann::json::object());
      },
      how);
  clustering = read_clusters_json(b.opt.out / "clusters.json");
  b.bundle_files.push_back("clusters.json");
  b.manifest.timings["cluster_s"] = seconds_since(t0);
  b.log.note(std::string(how != Source::Computed ? "clusters done before, skipped" : "clustered") +
             ": sizes " + nlohmann::json(clustering.sizes()).dump());
  b.log.end_step(b.manifest.timings["cluster_s"]);
  return key;
}

PcaRecord pca_record(const ShapeSpace& space) {
  PcaRecord rec;
  for (size_t k = 0; k < space.clusters.size(); ++k) {
    const ShapeCluster& c = space.clusters[k];
    ClusterSummary s;
    s.index = static_cast<int>(k);
    s.size = static_cast<int>(c.members.size());
    s.components = c.pca.size();
    double loo_sum = 0;
    int loo_n = 0;
    for (size_t j = 0; j < c.members.size(); ++j) {
      s.members.push_back(c.members[j].name);
      const double e = space.loo.divide_conquer[c.rows[j]];
      if (std::isfinite(e)) loo_sum += e, ++loo_n;
    }
    s.variance.assign(c.pca.variance.data(), c.pca.variance.data() + c.pca.variance.size());
    s.variance_ratio.assign(c.pca.variance_ratio.data(),
                            c.pca.variance_ratio.data() + c.pca.variance_ratio.size());
    s.loo_mm = loo_n ? loo_sum / loo_n : std::numeric_limits<double>::quiet_NaN();
    rec.clusters.push_back(std::move(s));
  }
  for (size_t r = 0; r < space.names.size(); ++r)
    rec.loo[space.names[r]] = {space.loo.divide_conquer[r], space.loo.single_pca[r], space.loo.retrieval[r]};
  rec.loo_table = loo_table(space);
  return rec;
}

// Per-cluster PCA → merge_mean_car_shape/, pca_components/, basis.json; the clusters' and cars' figures.
void pca_step(Build& b, const std::string& cluster_key, const MeshSet& set, const Clustering& clustering) {
  const auto t0 = Clock::now();
  b.log.begin_step("pca", 0);
  b.manifest.params.pca = b.opt.pca;
  const std::string key =
      step_key({{"step", "pca"}, {"version", b.version}, {"cluster", cluster_key}, {"pca", b.opt.pca}});
  Source how;
  const PcaRecord rec = b.run_cached<PcaRecord>(
      "pca", key,
      [&] {
        const ShapeSpace space = build_shape_space(set, clustering, b.opt.pca);
        fs::remove_all(b.opt.out / "merge_mean_car_shape");
        fs::remove_all(b.opt.out / "pca_components");
        write_shape_bundle(b.opt.out, space, 1.0);
        std::vector<std::string> outputs = files_under(b.opt.out, "merge_mean_car_shape");
        for (const auto& f : files_under(b.opt.out, "pca_components")) outputs.push_back(f);
        outputs.push_back("basis.json");
        return std::make_pair(outputs, pca_record(space));
      },
      how);
  for (const auto& f : files_under(b.opt.out, "merge_mean_car_shape")) b.bundle_files.push_back(f);
  for (const auto& f : files_under(b.opt.out, "pca_components")) b.bundle_files.push_back(f);
  b.bundle_files.push_back("basis.json");
  b.manifest.clusters = rec.clusters;
  std::map<std::string, CarRecord*> by_name;
  for (auto& c : b.manifest.cars) by_name[c.name] = &c;
  for (const auto& cl : rec.clusters)
    for (const auto& name : cl.members)
      if (by_name.count(name)) by_name[name]->cluster = cl.index;
  for (const auto& [name, l] : rec.loo)
    if (by_name.count(name)) by_name[name]->loo = l;
  b.manifest.timings["pca_s"] = seconds_since(t0);
  b.log.end_step(b.manifest.timings["pca_s"]);
}

// The converted meshes' vertices, in the mesh set's order.
std::vector<Eigen::MatrixXd> set_vertices(const MeshSet& set) {
  std::vector<Eigen::MatrixXd> meshes;
  for (int i = 0; i < set.size(); ++i) meshes.push_back(set.vertices_of(i));
  return meshes;
}

// The 66-keypoint vote → kpts_mapping/kpts_mapping.npy, landmarks.json; then keypoints.json (names, flip
// pairs and confidence of the table, landmarks/keypoint_semantics.h).
void landmarks_step(Build& b, const MeshSet& set) {
  const auto t0 = Clock::now();
  b.log.begin_step("landmarks", 0);
  const BuildOptions& opt = b.opt;
  b.manifest.params.landmarks = LandmarkParams{opt.vote, opt.robust, opt.surface, opt.landmark_split};
  const fs::path reference = opt.gsnet.empty() ? fs::path() : opt.gsnet / "kpts_mapping" / "kpts_mapping.npy";
  const std::string key = step_key({{"step", "landmarks"},
                                    {"version", b.version},
                                    {"meshes", mesh_hashes(b)},
                                    {"annotations", b.manifest.inputs.annotations->sha256},
                                    {"intrinsics", b.manifest.inputs.intrinsics->sha256},
                                    {"models", b.manifest.inputs.models.sha256},
                                    {"landmarks", *b.manifest.params.landmarks},
                                    {"reference", reference.empty() ? "" : sha256_file(reference)}});
  Source how;
  const LandmarksRecord rec = b.run_cached<LandmarksRecord>(
      "landmarks", key,
      [&] {
        LandmarkJob job;
        job.meshes = opt.out / "converted";
        job.annotations = opt.annotations;
        job.models = opt.models;
        job.intrinsics = opt.intrinsics;
        job.out = opt.out;
        job.vote = opt.vote;
        job.robust = opt.robust;
        job.surface = opt.surface;
        job.split = opt.landmark_split;
        if (!reference.empty()) {
          job.reference = reference;
          job.reference_meshes = opt.gsnet / "car_deform_result";
          job.reference_scale = 1.0 / kGsnetScale;
        }
        const LandmarkJobResult r = run_landmark_job(job);
        const fs::path out_abs = fs::absolute(opt.out);
        auto rel = [&](const fs::path& p) { return fs::absolute(p).lexically_relative(out_abs).string(); };
        std::vector<std::string> files{rel(r.kpts_mapping_file), rel(r.landmarks_json_file)};
        if (!r.surface_points_file.empty()) files.push_back(rel(r.surface_points_file));
        return std::make_pair(files, r.record);
      },
      how);
  b.bundle_files.push_back("kpts_mapping/kpts_mapping.npy");
  b.bundle_files.push_back("landmarks.json");
  if (rec.settings.surface.enabled) b.bundle_files.push_back("kpts_mapping/surface_points.json");
  b.manifest.landmarks = rec;

  const std::string kp_key = step_key({{"step", "keypoints"},
                                       {"version", b.version},
                                       {"landmarks", key},
                                       {"template", b.templ_sha},
                                       {"flip_pairs", flip_pairs_rule()}});
  Source kp_how;
  b.manifest.keypoints = b.run_cached<KeypointSummary>(
      "keypoints", kp_key,
      [&] {
        const KeypointRecord k = vote_keypoint_record(
            opt.annotations, rec.keypoints, read_kpts_mapping(opt.out / "kpts_mapping" / "kpts_mapping.npy"),
            set_vertices(set), b.mirror.vertex);
        write_keypoint_record(opt.out / "keypoints.json", k);
        return std::make_pair(std::vector<std::string>{"keypoints.json"}, keypoint_summary(k));
      },
      kp_how);
  b.bundle_files.push_back("keypoints.json");
  b.manifest.timings["landmarks_s"] = seconds_since(t0);
  b.log.note(std::string(how != Source::Computed ? "landmarks done before, skipped" : "landmarks voted") +
             ": in-sample median " + std::to_string(rec.error.in_sample.median_px) + " px");
  b.log.end_step(b.manifest.timings["landmarks_s"]);
}

// The files of a landmark table that was not voted (transferred, or from 3D keypoints), all relative to the
// bundle: the table, keypoints.json and landmarks.json.
const std::vector<std::string> kGivenTableFiles = {"kpts_mapping/kpts_mapping.npy", "keypoints.json",
                                                   "landmarks.json"};

// Writes those files: `table` as kpts_mapping.npy with `top` candidates per keypoint, `keypoints`, and
// `record` as landmarks.json. Returns what run_cached wants: the files and the record.
template <typename Record>
std::pair<std::vector<std::string>, Record> write_given_table(
    const Build& b, const std::vector<std::vector<LandmarkCandidate>>& table, int top,
    const KeypointRecord& keypoints, const Record& record) {
  LandmarkVote vote;
  for (const auto& c : table) vote.keypoints.push_back({c, 0, 0});
  write_kpts_mapping(b.opt.out / kGivenTableFiles[0], vote, top);
  write_keypoint_record(b.opt.out / kGivenTableFiles[1], keypoints);
  write_text_atomically(b.opt.out / kGivenTableFiles[2], nlohmann::json(record).dump(2) + "\n");
  return {kGivenTableFiles, record};
}

// The manifest's side of such a step: its keypoint summary, its files, its time and a line of progress.
void finish_given_table(Build& b, const KeypointSummary& summary, Clock::time_point t0,
                        const std::string& note) {
  b.manifest.keypoints = summary;
  for (const auto& f : kGivenTableFiles) b.bundle_files.push_back(f);
  b.manifest.timings["landmarks_s"] = seconds_since(t0);
  b.log.note(note);
  b.log.end_step(b.manifest.timings["landmarks_s"]);
}

// The landmark table of another bundle of the same topology, carried over with a confidence per landmark
// (landmarks/transfer_landmarks.h) → kpts_mapping/kpts_mapping.npy, keypoints.json, landmarks.json; and the
// source's kpts_mapping/surface_points.json, copied exactly, when it has one.
void transfer_landmarks_step(Build& b, const MeshSet& set) {
  const auto t0 = Clock::now();
  b.log.begin_step("landmarks", 0);
  const fs::path& from = b.opt.landmarks_from;
  const fs::path src_table = from / "kpts_mapping" / "kpts_mapping.npy";
  const fs::path src_kp = from / "keypoints.json";
  const std::string surface_file = "kpts_mapping/surface_points.json";
  const fs::path src_sp = from / surface_file;
  const std::string key = step_key({{"step", "landmarks_transfer"},
                                    {"version", b.version},
                                    {"flip_pairs", flip_pairs_rule()},
                                    {"meshes", mesh_hashes(b)},
                                    {"template", b.templ_sha},
                                    {"table", fs::exists(src_table) ? sha256_file(src_table) : ""},
                                    {"keypoints", fs::exists(src_kp) ? sha256_file(src_kp) : ""},
                                    {"surface_points", fs::exists(src_sp) ? sha256_file(src_sp) : ""}});
  Source how;
  const LandmarkTransferRecord rec = b.run_cached<LandmarkTransferRecord>(
      "landmarks", key,
      [&] {
        const LandmarkTransfer t = transfer_landmarks(from, set_vertices(set), b.TF, b.mirror.vertex);
        int top = 1;
        for (const auto& c : t.table) top = std::max(top, static_cast<int>(c.size()));
        LandmarkTransferRecord r{*b.manifest.inputs.landmarks_from, t.source_faces_sha256,
                                 keypoint_summary(t.record), t.record.details, std::nullopt};
        if (!t.surface_points_json.empty())
          r.surface_points = CarriedSurfacePoints{absolute_path(src_sp), sha256_file(src_sp)};
        auto written = write_given_table(b, t.table, top, t.record, r);
        if (r.surface_points) {
          write_text_atomically(b.opt.out / surface_file, t.surface_points_json);
          written.first.push_back(surface_file);
        }
        return written;
      },
      how);
  b.manifest.landmarks_transfer = rec;
  if (rec.surface_points) b.bundle_files.push_back(surface_file);
  b.log.note(rec.surface_points ? "surface points carried over from " + rec.surface_points->from
                                : "surface points: " + src_sp.string() + " absent, none written");
  finish_given_table(
      b, rec.keypoints, t0,
      std::string(how != Source::Computed ? "landmarks done before, skipped" : "landmarks transferred") +
          " from " + from.string());
}

// The landmark table selected from 3D keypoints given per CAD model (landmarks/keypoints3d.h), each model's
// points mapped into the bundle frame by its conversion's frame → kpts_mapping/kpts_mapping.npy,
// keypoints.json, landmarks.json.
void keypoints3d_step(Build& b, const MeshSet& set) {
  const auto t0 = Clock::now();
  b.log.begin_step("landmarks", 0);
  const fs::path& file = b.opt.keypoints3d;
  std::map<std::string, const CarRecord*> by_name;
  for (const auto& c : b.manifest.cars) by_name[c.name] = &c;
  nlohmann::json frames = nlohmann::json::object();
  for (const std::string& name : set.names) frames[name] = by_name.at(name)->conversion->preparation.frame;
  const std::string key = step_key({{"step", "landmarks_keypoints3d"},
                                    {"version", b.version},
                                    {"flip_pairs", flip_pairs_rule()},
                                    {"meshes", mesh_hashes(b)},
                                    {"frames", frames},
                                    {"template", b.templ_sha},
                                    {"top", b.opt.vote.top},
                                    {"keypoints3d", b.manifest.inputs.keypoints3d->sha256}});
  Source how;
  const Keypoints3dRecord rec = b.run_cached<Keypoints3dRecord>(
      "landmarks", key,
      [&] {
        const Keypoints3dFile in = read_keypoints3d(file);
        const std::vector<Eigen::MatrixXd> meshes = set_vertices(set);
        std::vector<CanonicalFrame> car_frames;
        for (const std::string& name : set.names)
          car_frames.push_back(by_name.at(name)->conversion->preparation.frame);
        const std::vector<Eigen::MatrixXd> points =
            keypoints3d_in_bundle_frame(in, file, set.names, car_frames);
        const Keypoints3dSelection sel =
            select_keypoints3d(meshes, points, set.F, b.opt.vote.top, file.string());
        const KeypointRecord k = keypoints3d_keypoint_record(in, b.manifest.inputs.keypoints3d->path, sel,
                                                             meshes, b.mirror.vertex);
        Keypoints3dRecord r;
        r.file = b.manifest.inputs.keypoints3d->path;
        r.sha256 = b.manifest.inputs.keypoints3d->sha256;
        r.frame_rule = keypoints3d_frame_rule();
        r.models = set.names;
        r.top = b.opt.vote.top;
        r.spacing_mm = sel.spacing_mm;
        r.confidence_rule = keypoints3d_confidence_rule();
        r.shared_vertices = sel.shared_vertices;
        r.keypoints = sel.keypoints;
        r.summary = keypoint_summary(k);
        return write_given_table(b, sel.table, b.opt.vote.top, k, r);
      },
      how);
  b.manifest.landmarks_keypoints3d = rec;
  finish_given_table(
      b, rec.summary, t0,
      std::string(how != Source::Computed ? "landmarks done before, skipped" : "landmarks selected") +
          " from the 3D keypoints of " + file.string());
}

// Whether the runtime loads the bundle, said in the manifest rather than left for a training job to find.
void runtime_check(Build& b) {
  RuntimeCheck check;
  try {
    const ShapeBasis basis = ShapeBasis::load(b.opt.out);
    check.loadable = true;
    check.clusters = basis.num_clusters();
    check.components = basis.num_components();
  } catch (const Error& e) {
    check.reason = e.what();
    b.log.note(std::string("warning: the runtime cannot load this bundle: ") + e.what());
  }
  b.manifest.runtime = check;
}

// Hashes the bundle's files and writes manifest.json.
BuildSummary write_manifest(Build& b, bool complete) {
  Manifest& m = b.manifest;
  m.files.clear();
  for (const auto& f : b.bundle_files) m.files[f] = sha256_file(b.opt.out / f);
  m.timings["total_s"] = seconds_since(b.t_start);
  m.complete = complete;
  write_text_atomically(b.opt.out / "manifest.json", nlohmann::json(m).dump(2) + "\n");
  return {m, m.run, complete};
}

}  // namespace

EvalOptions eval_preset(const std::string& text) {
  EvalOptions o;
  if (text == "default") return o;
  if (text != "quick") throw Error("evaluation preset '" + text + "': expected quick or default");
  o.views = 24;
  o.resolution = 128;
  o.visibility_views = 48;
  o.visibility_resolution = 256;
  o.mesh_samples = 4000;
  o.cad_candidates = 8000;
  return o;
}

std::string conversion_key(const std::string& cad_sha256, const std::string& template_sha256,
                           const PrepareOptions& prepare, const DeformOptions& options) {
  return step_key({{"step", "convert"},
                   {"version", SHAPEKIT_VERSION},
                   {"cad", cad_sha256},
                   {"template", template_sha256},
                   {"prepare", prepare},
                   {"deform", options}});
}

void validate_build_options(const BuildOptions& opt) {
  if (opt.shard_count < 1 || opt.shard_index < 0 || opt.shard_index >= opt.shard_count)
    throw Error("shard " + std::to_string(opt.shard_index) + "/" + std::to_string(opt.shard_count) +
                ": expected 0 <= i < n");
  check_frame_options(opt.prepare.frame, "shapekit build");
  const bool shard = opt.shard_count > 1;
  if (shard && !opt.from_shards.empty()) throw Error("--shard and --from-shards cannot be combined");
  if (opt.import_only && opt.from_shards.empty()) throw Error("--import-only needs --from-shards");
  if (!opt.mark_failed.empty() && !shard) throw Error("--mark-failed needs --shard");
  if (!opt.until.empty() && opt.until != "cluster" && opt.until != "pca")
    throw Error("--until '" + opt.until + "': expected cluster or pca");
  if (!opt.until.empty() && shard) throw Error("--until and --shard cannot be combined");
  if (!fs::is_regular_file(opt.models))
    throw Error("'" + opt.models.string() + "': car models file not found");
  if (!fs::is_directory(opt.cad_dir)) throw Error("'" + opt.cad_dir.string() + "': CAD folder not found");
  const bool annotated = !opt.annotations.empty() || !opt.intrinsics.empty();
  if (!opt.keypoints3d.empty() && !opt.landmarks_from.empty())
    throw Error(
        "--keypoints3d and --landmarks-from cannot be combined: give one source of the landmark table");
  if ((!opt.keypoints3d.empty() || !opt.landmarks_from.empty()) && annotated)
    throw Error(
        std::string(opt.keypoints3d.empty() ? "--landmarks-from" : "--keypoints3d") +
        " and --annotations/--intrinsics cannot be combined: the landmark table comes from one source");
  if (!opt.landmarks_from.empty() && !fs::is_directory(opt.landmarks_from / "kpts_mapping"))
    throw Error("'" + opt.landmarks_from.string() + "': --landmarks-from is not a bundle (no kpts_mapping/)");
  if (!opt.keypoints3d.empty()) {
    if (!fs::is_regular_file(opt.keypoints3d))
      throw Error("'" + opt.keypoints3d.string() + "': 3D keypoints file not found");
    std::vector<std::string> names;
    for (const CarModel& m : read_car_models(opt.models)) names.push_back(m.name);
    check_keypoints3d_models(read_keypoints3d(opt.keypoints3d), opt.keypoints3d, names);
  }
  if (!shard && opt.landmarks_from.empty() && opt.keypoints3d.empty())
    for (const auto& p : {opt.annotations, opt.intrinsics})
      if (p.empty() || !fs::is_regular_file(p))
        throw Error("'" + p.string() + "': annotations and intrinsics files are required for a full build");
  for (const auto& dir : opt.from_shards)
    if (!fs::is_directory(dir / "steps"))
      throw Error("'" + dir.string() + "': not a shard bundle (no steps/)");
  if (!opt.gsnet.empty() && !fs::is_directory(opt.gsnet / "car_deform_result"))
    throw Error("'" + opt.gsnet.string() + "': not a GSNet release folder (no car_deform_result/)");
  if (opt.landmark_split != "all" && opt.landmark_split != "a" && opt.landmark_split != "b")
    throw Error("--split '" + opt.landmark_split + "': expected all, a or b");
  if (opt.threads < 1) throw Error("threads " + std::to_string(opt.threads) + ": expected at least 1");
  validate_deform_options(opt.deform);
  validate_eval_options(opt.eval);
  if (opt.cluster.k < 1) throw Error("--clusters " + std::to_string(opt.cluster.k) + ": expected at least 1");
  if (opt.cluster.kmeans.restarts < 1)
    throw Error("--restarts " + std::to_string(opt.cluster.kmeans.restarts) + ": expected at least 1");
  if (opt.cluster.kmeans.max_iterations < 1) throw Error("k-means max_iterations: expected at least 1");
  if (opt.pca.max_components < 1)
    throw Error("--max-components " + std::to_string(opt.pca.max_components) + ": expected at least 1");
  if (!(opt.pca.explained_variance > 0 && opt.pca.explained_variance <= 1))
    throw Error("--explained-variance " + std::to_string(opt.pca.explained_variance) + ": expected (0, 1]");
  if (!(std::isfinite(opt.pca.shrinkage) && opt.pca.shrinkage >= 0))
    throw Error("--shrinkage " + std::to_string(opt.pca.shrinkage) + ": expected a finite number >= 0");
  if (opt.vote.top < 1)
    throw Error("landmark candidates (top) " + std::to_string(opt.vote.top) + ": expected at least 1");
  if (!(opt.vote.depth_tolerance >= 0) || !std::isfinite(opt.vote.depth_tolerance))
    throw Error("landmark depth tolerance: expected a finite value >= 0");
  if (!(opt.robust.max_tilt_deg >= 0 && opt.robust.max_tilt_deg <= 180) ||
      !(opt.robust.reprojection_factor > 0) || !std::isfinite(opt.robust.reprojection_factor))
    throw Error(
        "robust vote: max tilt must be in [0, 180] degrees and the outlier factor positive and finite");
  if (opt.prepare.max_faces < 0 || (opt.prepare.max_faces > 0 && opt.prepare.max_faces < 4))
    throw Error("--max-faces " + std::to_string(opt.prepare.max_faces) + ": expected 0 (none) or at least 4");
  if (opt.prepare.close_holes < 0 || (opt.prepare.close_holes > 0 && opt.prepare.close_holes < 3))
    throw Error("--close-holes " + std::to_string(opt.prepare.close_holes) +
                ": expected 0 (off) or at least 3 corners");
  check_writable_folder(opt.out);
}

BuildSummary build_bundle(const BuildOptions& opt, ProgressLog& log) {
  validate_build_options(opt);
  const ExclusiveLock lock(opt.out / "steps" / "build.lock");
  if (const int n = remove_stale_temporaries(opt.out))
    log.note("removed " + std::to_string(n) + " temporary file(s) of an interrupted run");
  Build b(opt, log);
  prepare(b);
  if (!opt.mark_failed.empty()) {
    for (CarRecord& row : b.manifest.cars) {
      row.status = CarStatus::Failed;
      row.error = opt.mark_failed;
    }
    settle_failures(b);
    b.manifest.shard = ShardRecord{opt.shard_index, opt.shard_count};
    return write_manifest(b, false);
  }
  if (b.mirror.symmetric())
    write_mirror_npy(opt.out / "mirror.npy", b.mirror.vertex);
  else
    fs::remove(opt.out / "mirror.npy");  // a previous build's, with another template
  if (b.mirror.symmetric()) b.bundle_files.push_back("mirror.npy");
  convert_step(b);
  evaluate_step(b, false);
  if (!opt.gsnet.empty()) evaluate_step(b, true);
  settle_failures(b);
  if (opt.shard_count > 1) {
    b.manifest.shard = ShardRecord{opt.shard_index, opt.shard_count};
    const BuildSummary s = write_manifest(b, false);
    check_failures(b);
    return s;
  }
  if (b.manifest.run.failed > 0) {
    if (!opt.allow_failures) write_manifest(b, false);
    check_failures(b);
  }

  // A mesh left in converted/ by a car no longer in the table would join the set: drop it.
  std::set<std::string> names;
  for (const auto& c : b.manifest.cars) names.insert(c.name);
  for (const auto& rel : files_under(opt.out, "converted"))
    if (!names.count(fs::path(rel).stem().string()) && fs::path(rel).extension() == ".obj")
      fs::remove(opt.out / rel);

  if (!opt.landmarks_from.empty()) {
    b.manifest.inputs.landmarks_from = absolute_path(opt.landmarks_from);
  } else if (!opt.keypoints3d.empty()) {
    b.manifest.inputs.keypoints3d = input_entry(opt.keypoints3d);
  } else {
    b.manifest.inputs.annotations = input_entry(opt.annotations);
    b.manifest.inputs.intrinsics = input_entry(opt.intrinsics);
  }
  MeshSet set;
  Clustering clustering;
  const std::string cluster_key = cluster_step(b, set, clustering);
  // A partial run writes no manifest: manifest.json is the finished bundle's (a workflow's last job's).
  if (opt.until == "cluster") return {b.manifest, b.manifest.run, false};
  pca_step(b, cluster_key, set, clustering);
  if (opt.until == "pca") return {b.manifest, b.manifest.run, false};
  if (!opt.landmarks_from.empty())
    transfer_landmarks_step(b, set);
  else if (!opt.keypoints3d.empty())
    keypoints3d_step(b, set);
  else
    landmarks_step(b, set);
  runtime_check(b);
  return write_manifest(b, true);
}

}  // namespace shape
