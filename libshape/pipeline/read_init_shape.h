#pragma once
// The start shape of a conversion (DeformInit::Shape) from a mesh file: its vertices, the file and the
// file's SHA-256 (what the conversion record and cache key keep in the vertices' place). One reader for
// `shapekit deform --init-mesh` and `shapekit build --init-mesh`.
#include <filesystem>

#include "libshape/deform/deform_to_template.h"

namespace shape {

// Reads any mesh format read_mesh accepts. Throws shape::Error naming the file as read_mesh does (missing,
// unreadable, empty, NaN/Inf), and when the file cannot be hashed.
InitShape read_init_shape(const std::filesystem::path& file);

}  // namespace shape
