// shapekit build: CAD set → shape bundle (convert, evaluate, cluster, PCA, landmarks, manifest), resumable
// and shardable (libshape/pipeline/build_bundle.h).
#include <iostream>
#include <memory>

#include "apps/shapekit/command.h"
#include "apps/shapekit/prepare_options.h"
#include "apps/shapekit/validators.h"
#include "libshape/core/error.h"
#include "libshape/deform/deform_options_json.h"
#include "libshape/deform/deform_preset.h"
#include "libshape/pipeline/build_bundle.h"
#include "libshape/pipeline/read_init_shape.h"

namespace {

struct Options {
  shape::BuildOptions build;
  std::string schedule = "default", eval = "default", shard, normalization = "center", init_mesh,
              mirror_plane = "search";
  int views = 0;
  double symmetry_min_mirror_iou = shape::DeformOptions().symmetry_min_cad_mirror_iou;
  bool quiet = false, log_json = false, no_symmetry = false;
  bool no_surface_points = false;
};

// "i/n" → (i, n).
void parse_shard(const std::string& text, shape::BuildOptions& b) {
  const auto slash = text.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    size_t used_i = 0, used_n = 0;
    b.shard_index = std::stoi(text.substr(0, slash), &used_i);
    b.shard_count = std::stoi(text.substr(slash + 1), &used_n);
    if (used_i != slash || used_n != text.size() - slash - 1) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw shape::Error("--shard '" + text + "': expected i/n, e.g. 0/4");
  }
}

shapekit::Command cmd(
    "build",
    "CAD set -> shape bundle: convert, evaluate, cluster, PCA, landmarks, manifest (resumable, shardable)",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      auto& b = o->build;
      app.add_option("--cad", b.cad_dir, "folder of CAD models (NAME.json as ApolloCar3D's car_models_json)")
          ->required();
      app.add_option("--models", b.models, "car_models.csv")->required();
      app.add_option("--annotations", b.annotations, "keypoints_vote.json (not needed with --shard)");
      app.add_option("--intrinsics", b.intrinsics, "camera_intrinsic.json (not needed with --shard)");
      app.add_option("--out", b.out, "bundle folder (created; a rerun resumes it)")->required();
      app.add_option("--template", b.template_path,
                     "template mesh (default: the 1352-vertex spherified cube)");
      app.add_option("--schedule", o->schedule,
                     "conversion schedule: quick, default, reference or RES:SIGMA:ITERS,...")
          ->capture_default_str();
      app.add_option("--views", o->views, "conversion training views (0: the schedule's)")
          ->check(shapekit::int_range(0, 100000));
      app.add_option("--init-mesh", o->init_mesh,
                     "start every conversion from this mesh of the template's topology (e.g. shapekit "
                     "mean-shape of a first build's meshes), scaled to each CAD's box");
      app.add_flag("--no-symmetry", o->no_symmetry,
                   "conversion: let the template's mirror pairs move independently (default: symmetric)");
      shapekit::add_symmetry_floor_option(app, o->symmetry_min_mirror_iou);
      shapekit::add_mirror_plane_option(app, o->mirror_plane);
      app.add_option("--eval", o->eval, "evaluation preset: quick or default")->capture_default_str();
      app.add_option("--clusters", b.cluster.k, "number of shape clusters")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--restarts", b.cluster.kmeans.restarts, "k-means restarts")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 1000000));
      app.add_option("--normalization", o->normalization, "cluster on: none, center, center-scale")
          ->capture_default_str()
          ->check(CLI::IsMember({"none", "center", "center-scale"}));
      app.add_option("--max-components", b.pca.max_components, "PCA components per cluster, at most")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--explained-variance", b.pca.explained_variance,
                     "PCA: keep components up to this ratio")
          ->capture_default_str()
          ->check(shapekit::finite_range(0.0, 1.0, true));
      app.add_option("--shrinkage", b.pca.shrinkage,
                     "PCA: prior cars of the whole set's covariance in each cluster's (0: none)")
          ->capture_default_str()
          ->check(shapekit::finite_range(0.0, 1e9));
      app.add_flag("--no-surface-points", o->no_surface_points,
                   "keep the voted landmarks at their vertices (no kpts_mapping/surface_points.json)");
      app.add_option("--split", b.landmark_split, "landmark vote split: all, a or b")
          ->capture_default_str()
          ->check(CLI::IsMember({"all", "a", "b"}));
      app.add_option("--threads", b.threads, "cars converted and evaluated at a time, one per thread")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 256));
      app.add_flag("--allow-failures", b.allow_failures,
                   "build the bundle from the cars that converted (failed ones are listed in the manifest)");
      app.add_option("--landmarks-from", b.landmarks_from,
                     "take the landmark table (and surface points, where it has them) from this bundle (same "
                     "template topology) instead of voting; no annotations needed");
      app.add_option("--keypoints3d", b.keypoints3d,
                     "take the landmarks from 66 3D points per CAD model (JSON, docs/landmarks.md) instead "
                     "of voting: the converted vertices nearest to them");
      app.add_option("--gsnet", b.gsnet, "GSNet release folder to compare with (evaluation and landmarks)");
      app.add_option("--shard", o->shard, "convert and evaluate only slice i of n (i/n), then stop");
      app.add_option("--from-shards", b.from_shards, "shard bundles whose finished cars to gather")
          ->expected(1, -1);
      shapekit::add_prepare_options(app, b.prepare);
      app.add_flag(
          "--import-only", b.import_only,
          "with --from-shards: convert and evaluate nothing here; a car no shard finished is failed, "
          "with its shard's error");
      app.add_option("--mark-failed", b.mark_failed,
                     "with --shard: compute nothing, record the slice's cars as failed with this reason "
                     "(for a job runner whose shard run was killed)");
      app.add_option("--until", b.until,
                     "stop after this step: cluster or pca (the manifest says incomplete)")
          ->check(CLI::IsMember({"cluster", "pca"}));
      app.add_flag("--quiet", o->quiet, "no progress output");
      app.add_flag("--log-json", o->log_json, "progress as JSON lines on stderr");
      return [o] {
        shape::BuildOptions b = o->build;
        b.deform = shape::deform_preset(o->schedule, !o->no_symmetry);
        b.surface.enabled = !o->no_surface_points;
        if (o->views > 0) b.deform.views = o->views;
        b.deform.mirror_plane = nlohmann::json(o->mirror_plane).get<shape::MirrorPlane>();
        b.deform.symmetry_min_cad_mirror_iou = o->symmetry_min_mirror_iou;
        if (!o->init_mesh.empty()) {
          b.deform.init = shape::DeformInit::Shape;
          b.deform.init_shape = shape::read_init_shape(o->init_mesh);
        }
        b.eval = shape::eval_preset(o->eval);
        b.cluster.normalization = shape::parse_shape_normalization(o->normalization);
        if (!o->shard.empty()) parse_shard(o->shard, b);
        shape::ProgressLog log(std::cerr, o->quiet      ? shape::LogMode::Quiet
                                          : o->log_json ? shape::LogMode::Json
                                                        : shape::LogMode::Text);
        const shape::BuildSummary s = shape::build_bundle(b, log);
        const shape::RunCounts& n = s.run;
        if (o->log_json)
          std::cerr << nlohmann::json{{"event", "finished"},    {"complete", s.complete},
                                      {"out", b.out.string()},  {"cars", n.cars},
                                      {"computed", n.computed}, {"reused", n.reused},
                                      {"imported", n.imported}, {"failed", n.failed}}
                           .dump()
                    << std::endl;
        else if (!o->quiet)
          std::cout << (s.complete          ? "bundle"
                        : b.shard_count > 1 ? "shard"
                                            : "partial bundle")
                    << " written to " << b.out.string() << ": " << n.cars << " cars (" << n.computed
                    << " converted, " << n.reused << " done before, " << n.imported << " from shards, "
                    << n.failed << " failed)" << std::endl;
        return 0;
      };
    });

}  // namespace
