// shapekit mean-shape --meshes DIR --out FILE: the start shape of a second conversion pass
// (deform/mean_box_shape.h), for `shapekit deform --init-mesh FILE`.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/shapekit/command.h"
#include "libshape/cluster/mesh_set.h"
#include "libshape/core/error.h"
#include "libshape/deform/mean_box_shape.h"
#include "libshape/io/write_mesh.h"

namespace {

struct Options {
  std::string meshes, out;
};

shapekit::Command cmd(
    "mean-shape",
    "Write the mean of a folder of converted meshes, each scaled to the unit box: the start shape of a "
    "second conversion pass (shapekit deform --init-mesh)",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--meshes", o->meshes, "folder of converted meshes of one topology (.obj, .ply)")
          ->required();
      app.add_option("--out", o->out, "output mesh (.obj or .ply); must not exist")->required();
      return [o] {
        if (std::filesystem::exists(o->out))
          throw shape::Error(o->out + ": exists; mean-shape does not replace a file");
        const shape::MeshSet set = shape::load_mesh_set(o->meshes);
        std::vector<Eigen::MatrixXd> meshes;
        std::vector<std::string> files;
        for (int i = 0; i < set.size(); ++i) {
          meshes.push_back(set.vertices_of(i));
          files.push_back(set.files[i].string());
        }
        Eigen::MatrixXd mean;
        shape::mean_box_shape(meshes, mean, files);
        shape::write_mesh(o->out, mean, set.F);
        std::printf("wrote %s: the mean of %d meshes (%d vertices), each scaled to the unit box\n",
                    o->out.c_str(), set.size(), set.vertices());
        return 0;
      };
    });

}  // namespace
