// shapekit pca --meshes DIR --clusters clusters.json --out BUNDLE: per-cluster PCA bases in GSNet's layout
// and the leave-one-out comparison (libshape/pca/shape_space.h).
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/check_writable.h"
#include "libshape/pca/reclustered_loo.h"
#include "libshape/pca/shape_space.h"

namespace {

constexpr double kGsnetScale = 0.35;

struct Options {
  std::string meshes, clusters, out, loo_report;
  bool gsnet_scale = false, recluster = false;
  double input_scale = 0;
  int max_components = shape::PcaOptions{}.max_components;
  double explained_variance = shape::PcaOptions{}.explained_variance;
  double shrinkage = shape::PcaOptions{}.shrinkage;
};

shapekit::Command cmd(
    "pca", "Per-cluster PCA shape bundle (GSNet layout) and leave-one-out comparison", [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--meshes", o->meshes, "folder of the clustered .obj meshes")->required();
      app.add_option("--clusters", o->clusters, "clusters.json from `shapekit cluster`")->required();
      app.add_option("--out", o->out, "bundle folder")->required();
      app.add_flag("--gsnet-scale", o->gsnet_scale, "write in GSNet's 0.35 scale (default: metres)");
      app.add_option("--input-scale", o->input_scale,
                     "the meshes' scale (default: the one clusters.json was made with)")
          ->check(shapekit::finite_range(0, 1e6, true));
      app.add_option("--max-components", o->max_components, "cap per cluster")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--explained-variance", o->explained_variance,
                     "keep the fewest components reaching this explained-variance ratio")
          ->capture_default_str()
          ->check(shapekit::finite_range(0, 1, true));
      app.add_option("--shrinkage", o->shrinkage,
                     "prior cars of the whole set's covariance mixed into each cluster's (0: none)")
          ->capture_default_str()
          ->check(shapekit::finite_range(0, 1e9));
      app.add_flag("--loo-recluster", o->recluster,
                   "also score divide-and-conquer with the clustering refitted without each held-out car "
                   "(k-means as recorded in clusters.json, once per car)");
      app.add_option("--loo-report", o->loo_report,
                     "also write the leave-one-out table (Markdown) to this file");
      return [o] {
        shape::check_writable_folder(o->out);
        if (!o->loo_report.empty()) shape::check_writable_file(o->loo_report);
        const shape::Clustering c = shape::read_clusters_json(o->clusters);
        const shape::MeshSet set =
            shape::load_mesh_set(o->meshes, o->input_scale > 0 ? o->input_scale : c.input_scale);
        shape::PcaOptions opt;
        opt.max_components = o->max_components;
        opt.explained_variance = o->explained_variance;
        opt.shrinkage = o->shrinkage;
        const shape::ShapeSpace space = shape::build_shape_space(set, c, opt);
        shape::write_shape_bundle(o->out, space, o->gsnet_scale ? kGsnetScale : 1.0);
        std::string table = shape::loo_table(space);
        if (o->recluster) {
          shape::ClusterOptions co;
          co.k = c.k;
          co.kmeans.restarts = c.restarts;
          co.kmeans.seed = c.seed;
          co.normalization = c.normalization;
          const shape::ReclusteredLoo r = shape::leave_one_out_reclustered(set.X, co, opt);
          char line[200];
          std::snprintf(line, sizeof line,
                        "\nDivide-and-conquer, clusters refitted without the held-out car: %.2f mm "
                        "(smallest fold cluster %d to %d cars)\n",
                        r.divide_conquer.mean(), r.smallest.minCoeff(), r.smallest.maxCoeff());
          table += line;
        }
        if (!o->loo_report.empty()) shape::write_text_atomically(o->loo_report, table);
        std::cout << o->out << ": " << space.clusters.size() << " clusters, components";
        for (const auto& k : space.clusters) std::cout << " " << k.pca.size();
        std::cout << "\nleave-one-out mean vertex error (mm, CAD frame):\n" << table;
        return 0;
      };
    });

}  // namespace
