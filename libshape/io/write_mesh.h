#pragma once
// Triangle-mesh output, written atomically (libshape/io/atomic_write.h).
#include <filesystem>

#include <Eigen/Core>

namespace shape {

// Writes `v x y z` / `f a b c` (1-based) with full double precision (17 significant digits), the layout
// of GSNet's release. Throws shape::Error when the file cannot be written.
void write_obj(const std::filesystem::path& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// Writes binary little-endian PLY with double vertices and int32 faces. Throws shape::Error.
void write_ply(const std::filesystem::path& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

// Chooses write_obj or write_ply by extension; throws shape::Error for any other extension.
void write_mesh(const std::filesystem::path& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F);

}  // namespace shape
