// shapekit sagittal --cad FILE_OR_DIR... [--yaw-scan DEG]: each CAD model's sagittal plane and asymmetry
// (libshape/mesh/sagittal_plane.h) in the canonical frame, one JSON line per model on stdout; asymmetric
// models are named on stderr. What symmetric conversion would mirror about, measured without converting.
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <omp.h>
#include <nlohmann/json.hpp>

#include "apps/shapekit/command.h"
#include "apps/shapekit/prepare_options.h"
#include "apps/shapekit/validators.h"
#include "libshape/io/mesh_files.h"
#include "libshape/io/read_mesh.h"
#include "libshape/mesh/prepare_cad.h"
#include "libshape/mesh/sagittal_plane.h"

namespace fs = std::filesystem;

namespace {

struct Options {
  std::vector<std::string> cad;
  shape::PrepareOptions prepare;
  shape::SagittalPlaneOptions sagittal;
  double yaw_scan = 0, yaw_step = 0.25;
  int threads = 2;
};

// The model turned by `deg` about the height axis (y) through its box centre.
Eigen::MatrixXd yawed(const Eigen::MatrixXd& V, double deg) {
  const Eigen::RowVector3d c = 0.5 * (V.colwise().minCoeff() + V.colwise().maxCoeff());
  const double a = deg * M_PI / 180, ca = std::cos(a), sa = std::sin(a);
  Eigen::MatrixXd out = V;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const double x = V(i, 0) - c.x(), z = V(i, 2) - c.z();
    out(i, 0) = c.x() + ca * x + sa * z;
    out(i, 2) = c.z() - sa * x + ca * z;
  }
  return out;
}

nlohmann::json survey(const fs::path& file, const Options& o) {
  Eigen::MatrixXd rawV, V;
  Eigen::MatrixXi rawF, F;
  shape::read_mesh(file, rawV, rawF);
  shape::prepare_cad(rawV, rawF, o.prepare, file.string(), V, F);
  const shape::SagittalPlane p = shape::sagittal_plane(V, F, o.sagittal, file.string());
  nlohmann::json j = {{"cad", file.string()}, {"plane", p}, {"plane_minus_box_m", p.offset - p.box_center}};
  if (o.yaw_scan > 0) {
    // The yaw (about the height axis) at which the model is most nearly symmetric, on a grid.
    double best_yaw = 0, best = p.asymmetry;
    const int n = static_cast<int>(std::floor(o.yaw_scan / o.yaw_step + 1e-9));
    for (int k = -n; k <= n; ++k) {
      if (k == 0) continue;
      const shape::SagittalPlane q =
          shape::sagittal_plane(yawed(V, k * o.yaw_step), F, o.sagittal, file.string());
      if (q.asymmetry < best) best = q.asymmetry, best_yaw = k * o.yaw_step;
    }
    j["yaw_deg"] = best_yaw;
    j["yaw_asymmetry"] = best;
  }
  return j;
}

shapekit::Command cmd(
    "sagittal",
    "Measure each CAD model's sagittal (mirror) plane and asymmetry in the canonical frame, without "
    "converting: one JSON line per model",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--cad", o->cad, "CAD mesh files or folders of them")->required();
      app.add_option("--samples", o->sagittal.samples, "surface samples per model")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 10000000));
      app.add_option("--keep", o->sagittal.keep,
                     "share of the smallest mirror distances the robust mean keeps")
          ->capture_default_str()
          ->check(shapekit::finite_range(0.0, 1.0));
      app.add_option("--search", o->sagittal.search, "half range of the plane's scan, × the width")
          ->capture_default_str()
          ->check(shapekit::finite_range(0.0, 1.0));
      app.add_option("--yaw-scan", o->yaw_scan,
                     "also find the yaw about the height axis (degrees, up to ± this, step --yaw-step) at "
                     "which the model is most symmetric (0: off)")
          ->check(shapekit::finite_range(0.0, 45.0));
      app.add_option("--yaw-step", o->yaw_step, "step of the yaw scan (degrees)")
          ->capture_default_str()
          ->check(shapekit::finite_range(0.001, 45.0));
      app.add_option("--threads", o->threads, "models measured in parallel")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 256));
      shapekit::add_prepare_options(app, o->prepare);
      return [o] {
        shape::check_frame_options(o->prepare.frame, "shapekit sagittal");
        const std::vector<fs::path> inputs(o->cad.begin(), o->cad.end());
        const auto files = shape::list_mesh_files(inputs);
        std::vector<nlohmann::json> rows(files.size());
        std::vector<std::string> errors(files.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(o->threads)
        for (int i = 0; i < static_cast<int>(files.size()); ++i) {
          try {
            rows[i] = survey(files[i], *o);
          } catch (const std::exception& e) {
            errors[i] = e.what();
          }
        }
        int failed = 0;
        for (size_t i = 0; i < files.size(); ++i) {
          if (!errors[i].empty()) {
            ++failed;
            std::cerr << "FAIL " << files[i].string() << ": " << errors[i] << "\n";
            continue;
          }
          std::cout << rows[i].dump() << "\n";
          const std::string warning = shape::asymmetry_warning(rows[i]["plane"].get<shape::SagittalPlane>());
          if (!warning.empty()) std::cerr << files[i].stem().string() << ": " << warning << "\n";
        }
        return failed ? 1 : 0;
      };
    });

}  // namespace
