#pragma once
// Triangle-mesh input. Every reader returns plain V (n×3, double) and F (m×3, 0-based int) and validates
// what it read: at least one vertex and one face, finite coordinates, face indices in range, not every
// vertex at one point, not every face of zero area. Polygons are fan-triangulated. Vertices are kept as the
// file lists them (none welded or dropped; STL's are three per triangle). Sizes a header declares are
// checked against the file's size before anything is allocated (io/input_file.h).
#include <cstdint>
#include <filesystem>
#include <string>

#include <Eigen/Core>

namespace shape {

// Reads any supported mesh file, chosen by extension (io/mesh_files.h decides which those are):
//  - `.json`: an ApolloCar3D CAD model (`vertices`, 1-based `faces`);
//  - `.obj`, `.ply`, `.off`, `.stl`: our own strict readers, which keep vertex order and count exactly
//    (assimp's importers split and re-order vertices, which would break the shared 1352-vertex topology,
//    and hang or crash on malformed files);
//  - the assimp formats of mesh_files.h (glTF, FBX, DAE, 3DS, ...): read_with_assimp, isolated.
// Throws shape::Error naming the file on a missing/unreadable file, an extension that is not a mesh format
// ("unreadable format"), malformed or truncated content, a face index out of range, NaN or infinite
// coordinates, an empty mesh, or a degenerate one (all vertices at one point, every face of zero area).
void read_mesh(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads an ApolloCar3D CAD JSON file (see read_mesh for errors).
void read_apollo_json(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads a Wavefront OBJ file: `v x y z`, `f a b c ...` with 1-based or negative (relative) indices,
// `a/b/c` forms accepted, `#` comments (to the end of any line) skipped; other records ignored (see
// read_mesh for errors).
void read_obj(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads a PLY file: ASCII, binary little- or big-endian; a `vertex` element with x, y, z of any scalar type
// and any other properties; a `face` element with a `vertex_indices` (or `vertex_index`) list of any
// integer types; other elements skipped. Also throws on a header that does not end in `end_header`, an
// element count the rest of the file cannot hold ("truncated"), or bytes after the last element.
void read_ply(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads an ASCII OFF file (OFF, COFF, NOFF, CNOFF, STOFF headers; `#` comments; colours, normals and
// texture coordinates ignored; 0-based indices). Also throws on binary or 4-D OFF, counts the file cannot
// hold ("truncated"), or content after the declared faces.
void read_off(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Reads an STL file, binary (exactly 84 + 50 n bytes) or ASCII (`solid` ... `endsolid`, several solids
// allowed). Also throws on a binary file of the wrong size ("truncated") or an ASCII one that breaks the
// facet / outer loop / vertex structure.
void read_stl(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Limits on an isolated assimp import.
struct AssimpLimits {
  double seconds = 120;                                 // wall time before the import is killed
  std::uint64_t memory_bytes = std::uint64_t{8} << 30;  // address space the import may add (not enforced
                                                        // under AddressSanitizer)
};

// Reads a file with assimp: the triangles of every mesh the scene's node tree references, each under its
// node's accumulated transform (root to node), merged; a mesh instanced by several nodes appears once per
// node, a mesh no node references not at all, and a mirroring transform reverses its triangles' winding.
// Coordinates are thus in the scene's frame as a viewer shows it (glTF as written; COLLADA after assimp's
// conversion of its stated up axis and unit to +y up and metres, which it puts into the root node). The
// import runs in a forked child process under `limits` and returns its triangles over a pipe, so a hang,
// abort or crash inside assimp is an error, not ours. Also throws shape::Error naming the file when the
// import exceeds a limit, crashes (the signal is named) or cannot be started.
void read_with_assimp(const std::filesystem::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F,
                      const AssimpLimits& limits = {});

// Checks what a reader produced; `what` names the source in the message. Throws shape::Error.
void validate_mesh_data(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::string& what);

}  // namespace shape
