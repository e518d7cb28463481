// shapekit eval --cad DIR --meshes DIR [--scale S] [--pattern GLOB] [--models CSV] [--template FILE]
// [--json FILE] [--per-view] [--view-pictures DIR [--view-picture-count K]]: compares converted meshes with
// their CAD models (libshape/eval/evaluate_set.h) and prints a per-car table and the set's mean and median;
// with --view-pictures, each car's worst views as a PNG (libshape/report/view_pictures.h).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/eval/eval_json.h"
#include "libshape/eval/evaluate_set.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/check_writable.h"
#include "libshape/report/view_pictures.h"

namespace {

struct Options {
  std::string cad, meshes, pattern = "*.obj", models, template_path, json, view_pictures;
  double scale = 1.0;
  int threads = 0, view_picture_count = 4;
  bool per_view = false;
  shape::EvalOptions eval;
};

std::string count(const std::optional<int>& n) { return n ? std::to_string(*n) : "-"; }

std::string row(const std::string& name, const shape::ShapeEval& e, bool counts) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-28s %7.4f %7.4f %8.4f %8.4f %8.4f %8.4f %7.2f", name.c_str(), e.iou,
                e.iou_min, e.accuracy, e.completeness, e.chamfer, e.hausdorff95, e.seconds);
  std::string line = buf;
  if (counts) {
    std::snprintf(buf, sizeof buf, " %6s %6s", count(e.self_intersections).c_str(),
                  count(e.flipped_faces).c_str());
    line += buf;
  }
  return line;
}

// The worst views of a car and its mean pixel shares lost each way, so that the table says where IoU goes.
void print_views(const std::string& name, std::vector<shape::ViewIoU> views) {
  if (views.empty()) return;
  double fp = 0, fn = 0;
  for (const auto& w : views) fp += w.false_positive_share, fn += w.false_negative_share;
  std::printf("%s: mean over %zu views: false-positive share %.4f, false-negative share %.4f; worst views:\n",
              name.c_str(), views.size(), fp / views.size(), fn / views.size());
  std::stable_sort(views.begin(), views.end(), [](const auto& a, const auto& b) { return a.iou < b.iou; });
  for (size_t k = 0; k < std::min<size_t>(5, views.size()); ++k)
    std::printf("  view %3d  azimuth %7.1f  elevation %6.1f  IoU %.4f  FP %.4f  FN %.4f\n", views[k].view,
                views[k].azimuth_deg, views[k].elevation_deg, views[k].iou, views[k].false_positive_share,
                views[k].false_negative_share);
}

void print_list(const char* what, const std::vector<std::string>& items) {
  if (items.empty()) return;
  std::cout << what << " (" << items.size() << "):";
  for (const auto& s : items) std::cout << " " << s;
  std::cout << "\n";
}

int run(const Options& o) {
  const auto start = std::chrono::steady_clock::now();
  shape::validate_eval_options(o.eval);
  if (!o.json.empty()) shape::check_writable_file(o.json);
  if (!o.view_pictures.empty()) {
    shape::check_view_picture_size(std::min(o.view_picture_count, o.eval.views), o.eval.resolution);
    shape::check_writable_folder(o.view_pictures);
  }
  const shape::MeshMatch match = shape::match_meshes(o.cad, o.meshes, o.pattern, o.models);
  const std::vector<shape::CarEvaluation> cars = shape::evaluate_pairs(
      match.pairs, o.scale, o.eval, o.threads, o.template_path, o.per_view || !o.view_pictures.empty());
  shape::EvalSummary summary = shape::summarize(cars);
  summary.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  std::printf("%-28s %7s %7s %8s %8s %8s %8s %7s %6s %6s\n", "car", "IoU", "IoUmin", "acc(m)", "comp(m)",
              "chamf(m)", "H95(m)", "time(s)", "selfX", "flip");
  for (const auto& c : cars)
    std::cout << (c.result ? row(c.pair.name, *c.result, true) : c.pair.name + "  FAILED: " + c.error)
              << "\n";
  if (summary.evaluated > 0) {
    std::cout << row("mean", summary.mean, false) << "\n" << row("median", summary.median, false) << "\n";
  }
  std::printf("self-intersections (selfX): %ld in all, %d of %d cars with any",
              summary.self_intersections_total, summary.cars_with_self_intersections,
              summary.self_intersections_checked);
  if (summary.flipped_checked > 0)
    std::printf("; flipped faces (flip): %ld in all, %d of %d cars with any", summary.flipped_faces_total,
                summary.cars_with_flipped_faces, summary.flipped_checked);
  std::printf("\n");
  std::printf(
      "%d evaluated, %d failed, %zu CAD models without a mesh, %zu meshes without a CAD model; %.1f s wall\n",
      summary.evaluated, summary.failed, match.missing_meshes.size(), match.missing_cad.size(),
      summary.wall_seconds);
  if (o.per_view)
    for (const auto& c : cars) print_views(c.pair.name, c.views);
  print_list("CAD models without a mesh", match.missing_meshes);
  print_list("meshes without a CAD model", match.missing_cad);

  if (!o.json.empty()) {
    nlohmann::json j;
    j["cad"] = o.cad;
    j["meshes"] = o.meshes;
    j["pattern"] = o.pattern;
    j["models"] = o.models;
    j["scale"] = o.scale;
    j["template"] = o.template_path;
    j["options"] = nlohmann::json(o.eval);
    j["cars"] = nlohmann::json::array();
    for (const auto& c : cars) {
      nlohmann::json car = {
          {"name", c.pair.name}, {"cad", c.pair.cad.string()}, {"mesh", c.pair.mesh.string()}};
      if (c.result)
        car["result"] = nlohmann::json(*c.result);
      else
        car["error"] = c.error;
      if (o.per_view && c.result) car["views"] = c.views;
      j["cars"].push_back(car);
    }
    j["summary"] = shape::to_json(summary);
    j["missing_meshes"] = match.missing_meshes;
    j["missing_cad"] = match.missing_cad;
    shape::write_text_atomically(o.json, j.dump(2) + "\n");
  }
  if (!o.view_pictures.empty()) {
    const auto written =
        shape::write_worst_view_pictures(cars, o.scale, o.eval, o.view_pictures, o.view_picture_count);
    std::printf(
        "%zu view pictures (the %d worst views of each car; grey both, red mesh only, blue CAD only) in %s\n",
        written.size(), o.view_picture_count, o.view_pictures.c_str());
  }
  if (summary.failed > 0) {
    std::cerr << "shapekit eval: " << summary.failed << " car(s) failed:";
    for (const auto& c : cars)
      if (!c.result) std::cerr << " " << c.pair.name;
    std::cerr << std::endl;
    return 1;
  }
  return 0;
}

shapekit::Command cmd(
    "eval",
    "Compare converted meshes with their CAD models: 100-view silhouette IoU, distances to the outer surface",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--cad", o->cad, "folder of CAD models (.json ApolloCar3D or any mesh format)")
          ->required();
      app.add_option("--meshes", o->meshes, "folder of converted meshes")->required();
      app.add_option("--scale", o->scale,
                     "multiplies the meshes' coordinates (GSNet's release: 2.857142857142857)")
          ->check(shapekit::finite_range(0, 1e6, true));
      app.add_option("--pattern", o->pattern, "glob selecting the mesh files (default *.obj)");
      app.add_option("--models", o->models,
                     "car_models.csv: meshes are named {id}.obj and matched to CAD models through the table");
      app.add_option(
          "--template", o->template_path,
          "count each mesh's faces flipped against this template (its faces must be the meshes' faces; "
          "`shapekit template --out FILE` writes the default one)");
      app.add_option("--json", o->json, "also write per-car figures and the summary to this JSON file");
      app.add_flag("--per-view", o->per_view,
                   "also give each view's IoU, direction and false-positive / false-negative pixel shares "
                   "(the 5 worst views per car printed, all of them under each car's \"views\" in --json)");
      CLI::Option* pictures =
          app.add_option("--view-pictures", o->view_pictures,
                         "write each evaluated car's worst views to this folder as <car>.png: pixels of both "
                         "meshes grey, of the converted mesh only red, of the CAD only blue");
      app.add_option("--view-picture-count", o->view_picture_count,
                     "views per picture, worst first (default 4)")
          ->check(shapekit::int_range(1, 100000))
          ->needs(pictures);
      app.add_option("--threads", o->threads, "OpenMP threads over cars (0: all cores)")
          ->check(shapekit::int_range(0, 256));
      app.add_option("--views", o->eval.views, "IoU viewpoints (default 100)")
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--res", o->eval.resolution, "IoU image size in pixels (default 256)")
          ->check(shapekit::int_range(1, 8192));
      app.add_option("--samples", o->eval.mesh_samples,
                     "surface samples on each converted mesh (default 20000)")
          ->check(shapekit::int_range(1, 100000000));
      app.add_option("--seed", o->eval.seed, "sampling seed (default 1)")
          ->check(shapekit::int_range(0, 9223372036854775807LL));
      return [o] { return run(*o); };
    });

}  // namespace
