#pragma once
// Triangle-mesh input. Every reader returns plain V (n×3, double) and F (m×3, 0-based int) and validates
// what it read: at least one vertex and one face, finite coordinates, face indices in range. Polygons are
// fan-triangulated.
#include <filesystem>

#include <Eigen/Core>

namespace shape {

// Reads any supported mesh file, chosen by extension:
//  - `.json`: an ApolloCar3D CAD model (`vertices`, 1-based `faces`);
//  - `.obj`: our own strict reader, which keeps vertex order and count exactly (assimp's importer splits
//    and re-orders vertices, which would break the shared 1352-vertex topology);
//  - anything else: assimp (PLY, STL, OFF, glTF, FBX, 3DS, DAE, ...), all meshes of the scene merged.
// Throws shape::Error naming the file on a missing/unreadable file, malformed or truncated content, a face
// index out of range, NaN or infinite coordinates, or an empty mesh.
void read_mesh(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads an ApolloCar3D CAD JSON file (see read_mesh for errors).
void read_apollo_json(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads a Wavefront OBJ file: `v x y z`, `f a b c ...` with 1-based or negative (relative) indices,
// `a/b/c` forms accepted; other records ignored (see read_mesh for errors).
void read_obj(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads any format assimp imports (see read_mesh for errors).
void read_with_assimp(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Checks what a reader produced; `what` names the source in the message. Throws shape::Error.
void validate_mesh_data(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::string& what);

}  // namespace shape
