// shapekit cluster --meshes DIR --k 4 --out DIR: k-means of same-topology meshes into clusters.json
// (libshape/cluster/clustering.h).
#include <iostream>
#include <memory>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/cluster/clustering.h"
#include "libshape/io/car_models.h"
#include "libshape/io/check_writable.h"

namespace {

struct Options {
  std::string meshes, out, models, normalization = shape::to_string(shape::ClusterOptions{}.normalization);
  int k = 4;
  int restarts = shape::KMeansOptions{}.restarts;
  std::uint64_t seed = 0;
  double input_scale = 1.0;
};

shapekit::Command cmd(
    "cluster", "K-means of a folder of same-topology meshes into clusters.json", [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--meshes", o->meshes, "folder of .obj meshes sharing one topology")->required();
      app.add_option("--out", o->out, "output folder (clusters.json is written there)")->required();
      app.add_option("--k", o->k, "number of clusters")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--restarts", o->restarts, "k-means++ restarts; the lowest inertia is kept")
          ->capture_default_str()
          ->check(shapekit::int_range(1, 1000000));
      app.add_option("--seed", o->seed, "random seed")
          ->capture_default_str()
          ->check(shapekit::int_range(0, 9223372036854775807LL));
      app.add_option("--normalize", o->normalization,
                     "compare meshes as they are (none), centred (center) or centred "
                     "and scaled to unit RMS radius (center-scale)")
          ->capture_default_str()
          ->check(CLI::IsMember({"none", "center", "center-scale"}));
      app.add_option("--input-scale", o->input_scale,
                     "the meshes' scale: coordinates are divided by it (0.35 for GSNet's release)")
          ->capture_default_str()
          ->check(shapekit::finite_range(0, 1e6, true));
      app.add_option("--models", o->models, "car_models.csv: map file names to model ids");
      return [o] {
        shape::check_writable_folder(o->out);
        shape::MeshSet set = shape::load_mesh_set(o->meshes, o->input_scale);
        if (!o->models.empty()) shape::assign_model_ids(set, shape::read_car_models(o->models));
        shape::ClusterOptions opt;
        opt.k = o->k;
        opt.kmeans.restarts = o->restarts;
        opt.kmeans.seed = o->seed;
        opt.normalization = shape::parse_shape_normalization(o->normalization);
        const shape::Clustering c = shape::cluster_mesh_set(set, opt);
        const std::filesystem::path file = std::filesystem::path(o->out) / "clusters.json";
        shape::write_clusters_json(file, c);
        std::cout << file.string() << ": " << set.size() << " meshes, k = " << c.k << ", sizes";
        for (int s : c.sizes()) std::cout << " " << s;
        std::cout << ", inertia " << c.inertia << ", silhouette "
                  << (c.silhouette ? std::to_string(*c.silhouette) : std::string("n/a")) << "\n";
        return 0;
      };
    });

}  // namespace
