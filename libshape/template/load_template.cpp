#include "libshape/template/load_template.h"

#include "libshape/io/read_mesh.h"
#include "libshape/mesh/mesh_info.h"
#include "libshape/template/spherified_cube.h"

namespace shape {

void load_template(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  if (path.empty()) {
    make_spherified_cube(15, V, F);
    return;
  }
  read_mesh(path, V, F);
  validate_closed_genus0(V, F, path.string());
}

}  // namespace shape
