#pragma once
// The template every conversion deforms: the default spherified cube, or a user's file.
#include <filesystem>

#include <Eigen/Core>

namespace shape {

// With an empty path: the default template (make_spherified_cube(15), 1352 vertices). Otherwise reads the
// file (any format read_mesh takes) and validates it with validate_closed_genus0; the vertices are kept as
// they are (conversion normalizes them). Throws shape::Error naming the file when it cannot be read or is
// not a closed genus-0 triangle mesh.
void load_template(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

}  // namespace shape
