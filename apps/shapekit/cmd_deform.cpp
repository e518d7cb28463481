// shapekit deform --cad FILE_OR_DIR... --out DIR [...]: converts CAD models to the template's topology
// (libshape/deform/deform_to_template.h), one car per thread, writing DIR/<stem>.obj and DIR/<stem>.json.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <omp.h>
#include <nlohmann/json.hpp>

#include "apps/shapekit/command.h"
#include "apps/shapekit/prepare_options.h"
#include "apps/shapekit/validators.h"
#include "libshape/core/error.h"
#include "libshape/deform/camera_angles.h"
#include "libshape/deform/deform_options_json.h"
#include "libshape/deform/deform_preset.h"
#include "libshape/deform/deform_to_template.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/check_writable.h"
#include "libshape/io/mesh_files.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/mesh/prepare_cad.h"
#include "libshape/pipeline/read_init_shape.h"
#include "libshape/pipeline/records.h"
#include "libshape/template/load_template.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::vector<std::string> cad;
  std::string out, templ, schedule = "default", init, cameras, init_mesh, mirror_plane = "search",
                          thin_stages;
  int views = 0, res = 0, iters = 0, threads = 2, views_per_iteration = -1, surface_views = 0,
      surface_res = 0, plateau_window = -1, surface_query_interval = 0, orientation_repair_rounds = -1,
      max_stage_repeats = -1, untangle_rounds = -1, completeness_samples = 0, completeness_stages = 0,
      completeness_query_interval = 0, thin_views = -1, thin_restarts = -1, thin_polish_steps = -1,
      thin_repair_rings = -2;  // −2: unset (−1 is a value)
  double surface_weight = -1, repeat_below_iou = -1, plateau_min_gain = -1, orientation_weight = -1,
         repeat_min_gain = -1, laplacian_weight = -1, flatten_weight = -1, thin_laplacian_weight = -1,
         thin_flatten_weight = -1, completeness_weight = -1, completeness_inside_weight = -1,
         thin_camera_distance = 0, thin_viewing_angle = 0, thin_polish_lr = 0;
  unsigned seed = 0;
  double symmetry_min_mirror_iou = shape::DeformOptions().symmetry_min_cad_mirror_iou;
  bool reference = false, no_symmetry = false, full_surface_queries = false;
  shape::PrepareOptions prepare;
};

shape::DeformOptions make_options(const Options& o) {
  shape::DeformOptions d = shape::rescale_schedule(
      shape::deform_preset(o.reference ? "reference" : o.schedule, !o.no_symmetry), o.res, o.iters);
  if (o.views > 0) d.views = o.views;
  if (o.views_per_iteration >= 0) d.views_per_iteration = o.views_per_iteration;
  d.seed = o.seed;
  d.symmetry_min_cad_mirror_iou = o.symmetry_min_mirror_iou;
  if (o.surface_weight >= 0) d.surface_weight = o.surface_weight;
  if (o.orientation_weight >= 0) d.orientation_weight = o.orientation_weight;
  if (o.orientation_repair_rounds >= 0) d.orientation_repair_rounds = o.orientation_repair_rounds;
  if (o.repeat_below_iou >= 0) d.repeat_below_iou = o.repeat_below_iou;
  if (o.repeat_min_gain >= 0) d.repeat_min_gain = o.repeat_min_gain;
  if (o.max_stage_repeats >= 0) d.max_stage_repeats = o.max_stage_repeats;
  if (o.laplacian_weight >= 0) d.laplacian_weight = o.laplacian_weight;
  if (o.flatten_weight >= 0) d.flatten_weight = o.flatten_weight;
  if (o.thin_laplacian_weight >= 0) d.thin_laplacian_weight = o.thin_laplacian_weight;
  if (o.thin_flatten_weight >= 0) d.thin_flatten_weight = o.thin_flatten_weight;
  if (o.untangle_rounds >= 0) d.untangle_rounds = o.untangle_rounds;
  if (o.thin_views >= 0) d.thin_views = o.thin_views;
  if (o.thin_restarts >= 0) d.thin_restarts = o.thin_restarts;
  if (o.thin_polish_steps >= 0) d.thin_polish_steps = o.thin_polish_steps;
  if (o.thin_polish_lr > 0) d.thin_polish_lr = o.thin_polish_lr;
  if (o.thin_repair_rings >= -1) d.thin_repair_rings = o.thin_repair_rings;
  if (o.thin_camera_distance > 0) d.thin_camera_distance = o.thin_camera_distance;
  if (o.thin_viewing_angle > 0) d.thin_viewing_angle_deg = o.thin_viewing_angle;
  if (o.thin_stages == "none")
    d.thin_stages.clear();
  else if (!o.thin_stages.empty()) {
    if (o.thin_stages.find(':') == std::string::npos)
      throw shape::Error("--thin-stages '" + o.thin_stages + "': expected none or RES:SIGMA:ITERS[,...]");
    d.thin_stages = shape::deform_preset(o.thin_stages).stages;
  }
  if (o.surface_views > 0) d.surface_views = o.surface_views;
  if (o.surface_res > 0) d.surface_resolution = o.surface_res;
  if (o.full_surface_queries) d.surface_half_queries = false;
  if (o.surface_query_interval > 0) d.surface_query_interval = o.surface_query_interval;
  if (o.completeness_weight >= 0) d.completeness_weight = o.completeness_weight;
  if (o.completeness_samples > 0) d.completeness_samples = o.completeness_samples;
  if (o.completeness_stages > 0) d.completeness_stages = o.completeness_stages;
  if (o.completeness_query_interval > 0) d.completeness_query_interval = o.completeness_query_interval;
  if (o.completeness_inside_weight >= 0) d.completeness_inside_weight = o.completeness_inside_weight;
  if (o.plateau_window >= 0) d.plateau_window = o.plateau_window;
  if (o.plateau_min_gain >= 0) d.plateau_min_gain = o.plateau_min_gain;
  d.mirror_plane = nlohmann::json(o.mirror_plane).get<shape::MirrorPlane>();
  std::string cameras = o.cameras;
  if (cameras.empty() && o.reference) {
    // SoftRas's own cameras where the shared data has them; otherwise the Fibonacci stand-in.
    const char* env = std::getenv("SHAPEKIT_SHARED_DIR");
    const fs::path softras = fs::path(env ? env : "../shared") / "reference" / "softras" / "camera.npy";
    if (fs::exists(softras)) cameras = softras.string();
    std::cerr << "shapekit deform --reference: "
              << (cameras.empty() ? "SoftRas's camera.npy not found, using 120 lattice views"
                                  : "SoftRas's cameras from " + cameras)
              << std::endl;
  }
  if (!cameras.empty()) d.camera_angles = shape::read_camera_angles(cameras);
  if (o.init == "template") d.init = shape::DeformInit::Template;
  if (o.init == "ellipsoid") d.init = shape::DeformInit::BoundingEllipsoid;
  if (o.init == "shrink-wrap") d.init = shape::DeformInit::ShrinkWrap;
  if (!o.init_mesh.empty()) {
    d.init = shape::DeformInit::Shape;
    d.init_shape = shape::read_init_shape(o.init_mesh);
  }
  shape::validate_deform_options(d);
  return d;
}

struct Setup {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
};

shape::ConversionRecord convert_one(const fs::path& file, const Setup& t, const shape::DeformOptions& d,
                                    const shape::PrepareOptions& prepare, const fs::path& out_dir) {
  Eigen::MatrixXd rawV, V;
  Eigen::MatrixXi rawF, F;
  shape::read_mesh(file, rawV, rawF);
  const shape::CadPreparation prep = shape::prepare_cad(rawV, rawF, prepare, file.string(), V, F);
  const shape::DeformResult r = shape::deform_to_template(V, F, t.V, t.F, d);
  const std::string stem = file.stem().string();
  shape::write_obj(out_dir / (stem + ".obj"), r.V, r.F);
  const shape::ConversionRecord rec = shape::make_conversion_record(
      file.string(), (out_dir / (stem + ".obj")).string(), prepare, prep, d, r, t.V);
  shape::write_text_atomically(out_dir / (stem + ".json"), nlohmann::json(rec).dump(2) + "\n");
  return rec;
}

shapekit::Command cmd(
    "deform", "Convert CAD models to the template's topology by soft-silhouette deformation",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option(
             "--cad", o->cad,
             "CAD mesh files or folders of them (.json ApolloCar3D, .obj, .ply, .off, .stl, glTF, ...)")
          ->required();
      app.add_option("--out", o->out, "output folder (<stem>.obj and <stem>.json per car)")->required();
      app.add_option("--template", o->templ,
                     "template mesh (closed genus 0; default: the 1352-vertex cube sphere)");
      app.add_option("--views", o->views,
                     "training views (default 64 in mirror pairs, 32 with --no-symmetry; reference 120)")
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--views-per-iter", o->views_per_iteration,
                     "views rendered per step (default 12; 0 = all)")
          ->check(shapekit::int_range(0, 100000));
      app.add_option("--res", o->res, "final resolution (earlier stages scale with it)")
          ->check(shapekit::int_range(4, 4096));
      app.add_option("--iters", o->iters, "total optimization steps, split over the stages")
          ->check(shapekit::int_range(1, 10000000));
      app.add_option("--threads", o->threads, "cars converted in parallel (default 2)")
          ->check(shapekit::int_range(1, 256));
      app.add_option("--seed", o->seed, "seed of the per-step view subsets")
          ->check(shapekit::int_range(0, 4294967295LL));
      app.add_option("--surface-weight", o->surface_weight,
                     "weight of the 3D term towards the CAD's outer surface (0: silhouettes only)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--surface-views", o->surface_views,
                     "views that decide the 3D term's outer CAD faces (default 100)")
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--surface-res", o->surface_res, "resolution of those views' hard renders (default 512)")
          ->check(shapekit::int_range(4, 4096));
      app.add_flag("--full-surface-queries", o->full_surface_queries,
                   "symmetric conversion: query the 3D term's nearest point for every vertex, not one per "
                   "mirror pair (the default, exact for a symmetric CAD and half the queries)");
      app.add_option(
             "--surface-query-interval", o->surface_query_interval,
             "re-query the 3D term's nearest points every N steps, keeping them in between (default 1)")
          ->check(shapekit::int_range(1, 1000000));
      app.add_option("--completeness-weight", o->completeness_weight,
                     "weight of the term pulling the mesh towards samples of the CAD's outer surface (the "
                     "3D term's other direction; default 0.4, 0: off)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--completeness-samples", o->completeness_samples,
                     "points drawn over the CAD for that term, the visible ones kept (default 2000)")
          ->check(shapekit::int_range(1, 10000000));
      app.add_option("--completeness-stages", o->completeness_stages,
                     "that term is on in the last N stages of the schedule (default 4)")
          ->check(shapekit::int_range(1, 1000));
      app.add_option("--completeness-query-interval", o->completeness_query_interval,
                     "re-query that term's nearest mesh points every N steps, keeping them in between "
                     "(default 20)")
          ->check(shapekit::int_range(1, 1000000));
      app.add_option("--completeness-inside-weight", o->completeness_inside_weight,
                     "weight of that term's samples lying inside the mesh (behind their nearest face) "
                     "relative to those outside (default 0.5)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--plateau-window", o->plateau_window,
                     "early stopping: end a stage once the mean loss of its last N steps is not below the "
                     "N before by --plateau-min-gain (0: off, the default)")
          ->check(shapekit::int_range(0, 1000000));
      app.add_option("--plateau-min-gain", o->plateau_min_gain,
                     "early stopping: the relative gain between the two windows below which a stage ends "
                     "(default 0.002)")
          ->check(shapekit::finite_range(0.0, 1.0));
      app.add_option("--orientation-weight", o->orientation_weight,
                     "weight of the barrier keeping faces turned as on the template (0: off; default 0.003)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--orientation-repair-rounds", o->orientation_repair_rounds,
                     "rounds of extra steps, the barrier ×10 each, while faces are flipped against the "
                     "template after the stages (0: no repair; default 3)")
          ->check(shapekit::int_range(0, 100));
      app.add_option("--schedule", o->schedule,
                     "quick, default, reference, or stages RES:SIGMA:ITERS[,...] on the default options");
      app.add_option("--repeat-below-iou", o->repeat_below_iou,
                     "repeat a stage (up to 3 times) while the training IoU at its resolution is below this "
                     "and still gaining (0: never)")
          ->check(shapekit::finite_range(0.0, 1.0));
      app.add_option(
             "--repeat-min-gain", o->repeat_min_gain,
             "a stage repeats only while its last round gained at least this much IoU (default 0.002)")
          ->check(shapekit::finite_range(0.0, 1.0));
      app.add_option("--max-stage-repeats", o->max_stage_repeats, "most repeats of one stage (default 3)")
          ->check(shapekit::int_range(0, 1000));
      app.add_option("--laplacian-weight", o->laplacian_weight,
                     "weight of the Laplacian regularizer (default 0.03)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--flatten-weight", o->flatten_weight,
                     "weight of the flatten regularizer (default 0.0003)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--thin-laplacian-weight", o->thin_laplacian_weight,
                     "Laplacian weight once a stage ends below --repeat-below-iou (thin parts; default 0.1)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--thin-flatten-weight", o->thin_flatten_weight,
                     "flatten weight once a stage ends below --repeat-below-iou (thin parts; default 0)")
          ->check(shapekit::finite_range(0.0, 1e6));
      app.add_option("--thin-stages", o->thin_stages,
                     "stages RES:SIGMA:ITERS[,...] run after the schedule once a stage ends below "
                     "--repeat-below-iou (thin parts), or none");
      app.add_option("--thin-views", o->thin_views,
                     "training views of the --thin-stages (0: the schedule's views go on)")
          ->check(shapekit::int_range(0, 100000));
      app.add_option("--thin-camera-distance", o->thin_camera_distance,
                     "distance of the --thin-views (the CAD's longest extent 1; default 1.6)")
          ->check(shapekit::finite_range(0.01, 1e6));
      app.add_option("--thin-viewing-angle", o->thin_viewing_angle,
                     "half field of view of the --thin-views in degrees (default 30)")
          ->check(shapekit::finite_range(0.01, 89.99));
      app.add_option("--thin-restarts", o->thin_restarts,
                     "once a conversion took the thin path, run it this many more times with the next seeds "
                     "and keep the run of the highest training IoU (0: one run; default 1)")
          ->check(shapekit::int_range(0, 1000));
      app.add_option(
             "--thin-polish-steps", o->thin_polish_steps,
             "thin parts: steps after the final repair that win back silhouette fit and keep the mesh "
             "clean (0: none; default 200)")
          ->check(shapekit::int_range(0, 100000));
      app.add_option("--thin-polish-lr", o->thin_polish_lr,
                     "learning rate of the --thin-polish-steps and of the local repair, normalized units "
                     "(default 2.5e-4)")
          ->check(shapekit::finite_range(1e-9, 1.0));
      app.add_option("--thin-repair-rings", o->thin_repair_rings,
                     "thin parts: the orientation repair moves only the defective faces' vertices and this "
                     "many rings around them (-1: the whole mesh, as without thin parts; default 4)")
          ->check(shapekit::int_range(-1, 1000));
      app.add_option("--untangle-rounds", o->untangle_rounds,
                     "rounds of the final repair (local untangling) removing flipped faces and "
                     "self-intersections left after the orientation repair (0: none; default 60; "
                     "docs/conversion.md, \"Final repair\")")
          ->check(shapekit::int_range(0, 100000));
      app.add_option(
          "--cameras", o->cameras,
          "training views from a .npy of (distance, elevation°, azimuth°) rows, SoftRas's look_at "
          "convention (e.g. ../shared/reference/softras/camera.npy with --reference); replaces --views");
      app.add_option("--init", o->init,
                     "initial shape: ellipsoid (the CAD's bounding ellipsoid), template (× 0.5, SoftRas), or "
                     "shrink-wrap (the ellipsoid wrapped onto the CAD's outer surface first)")
          ->check(CLI::IsMember({"ellipsoid", "template", "shrink-wrap"}));
      app.add_option(
             "--init-mesh", o->init_mesh,
             "start from this mesh of the template's topology (e.g. the mean of a first pass over the "
             "set), scaled to each CAD's box; replaces --init")
          ->excludes("--init");
      app.add_flag("--reference", o->reference,
                   "SoftRas demo_deform's configuration (120 views, 64², σ 1e-4, 2000 steps)");
      app.add_flag("--no-symmetry", o->no_symmetry,
                   "let the template's mirror pairs move independently (default: the result is exactly "
                   "mirror-symmetric about the width axis and half the views are rendered)");
      shapekit::add_symmetry_floor_option(app, o->symmetry_min_mirror_iou);
      shapekit::add_mirror_plane_option(app, o->mirror_plane);
      shapekit::add_prepare_options(app, o->prepare);
      return [o] {
        shape::check_frame_options(o->prepare.frame, "shapekit deform");
        const shape::DeformOptions d = make_options(*o);
        shape::check_writable_folder(o->out);
        const std::vector<fs::path> inputs(o->cad.begin(), o->cad.end());
        const auto files = shape::list_mesh_files(inputs);
        shape::check_output_folder(o->out, inputs, files, {".obj", ".json"}, "--out");
        Setup t;
        shape::load_template(o->templ, t.V, t.F);
        std::vector<std::string> errors(files.size());
        std::mutex log;
        int done = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(o->threads)
        for (int i = 0; i < static_cast<int>(files.size()); ++i) {
          std::string line;
          try {
            const shape::ConversionRecord j = convert_one(files[i], t, d, o->prepare, o->out);
            char buf[256];
            std::snprintf(buf, sizeof buf,
                          "ok  %s: train IoU %.4f, loss %.4f, %d steps, %.1f s (%.1f s CPU), %d flipped, %d "
                          "self-intersections",
                          files[i].stem().string().c_str(), j.quality.train_iou, j.losses.total, j.iterations,
                          j.seconds, j.cpu_seconds, j.quality.flipped_faces, j.quality.self_intersections);
            line = buf;
            line += "\n      frame: " + shape::describe(j.preparation.frame);
            if (j.symmetry_dropped) {
              char sym[160];
              std::snprintf(
                  sym, sizeof sym,
                  "\n      symmetry dropped: the CAD's mirror agreement %.4f is below %.2f, so it was "
                  "converted again without symmetry",
                  j.quality.cad_mirror_iou, j.parameters.symmetry_min_cad_mirror_iou);
              line += sym;
            }
            for (const shape::DeformRun& run : j.runs)
              if (run.kept)
                line += "\n      thin parts: kept the run of seed " + std::to_string(run.seed) + " of " +
                        std::to_string(j.runs.size()) + " (the highest training IoU)";
            for (const std::string& note : {shape::describe_repair(j.quality.local_repair),
                                            shape::describe_repair(j.quality.final_repair),
                                            shape::untangle_warning(j.quality.final_repair)})
              if (!note.empty()) line += "\n      " + note;
            if (j.quality.mirror_plane) {
              const std::string warning = shape::asymmetry_warning(*j.quality.mirror_plane);
              if (!warning.empty()) line += "\n      " + warning;
            }
          } catch (const std::exception& e) {
            errors[i] = e.what();
            line = "FAIL " + files[i].string() + ": " + e.what();
          }
          std::lock_guard<std::mutex> lock(log);
          std::cerr << "[" << ++done << "/" << files.size() << "] " << line << std::endl;
        }
        int failed = 0;
        for (size_t i = 0; i < files.size(); ++i)
          if (!errors[i].empty()) {
            if (failed++ == 0) std::cerr << "shapekit deform: failed:\n";
            std::cerr << "  " << files[i].string() << ": " << errors[i] << "\n";
          }
        std::cout << "converted " << files.size() - failed << " of " << files.size() << " into " << o->out
                  << std::endl;
        return failed ? 1 : 0;
      };
    });

}  // namespace
