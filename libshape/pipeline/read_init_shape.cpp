#include "libshape/pipeline/read_init_shape.h"

#include "libshape/io/read_mesh.h"
#include "libshape/pipeline/sha256.h"

namespace shape {

InitShape read_init_shape(const std::filesystem::path& file) {
  InitShape s;
  Eigen::MatrixXi faces;  // the template's faces are the conversion's; only the vertices start it
  read_mesh(file, s.V, faces);
  s.file = file.string();
  s.sha256 = sha256_file(file);
  return s;
}

}  // namespace shape
