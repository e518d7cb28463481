#pragma once
// What `shapekit inspect` checks before it draws a bundle: an inconsistent bundle is refused, and the problems
// that leave it drawable (a file of one car gone, a cluster of one car) are listed for the page and stderr.
#include <filesystem>
#include <string>
#include <vector>

#include "libshape/pipeline/records.h"
#include "libshape/runtime/shape_basis.h"

namespace shape {

// The problems of a complete bundle (manifest = its manifest.json, basis = ShapeBasis::load of it) that the
// report states and draws around, one line each, in a fixed order: a car whose conversion failed; a car's
// converted mesh or CAD file missing; a cluster with one member (no mode, no leave-one-out error); a
// cluster without components.
// Throws shape::Error naming manifest.json when the manifest and the basis disagree: another number of
// clusters or of components in a cluster, a cluster's size not its member count, a member that is no car of
// the manifest or a car whose cluster is out of range or does not list it, a template vertex count other
// than the basis's, or a variance list shorter than the components.
std::vector<std::string> bundle_problems(const std::filesystem::path& bundle, const Manifest& manifest,
                                         const ShapeBasis& basis);

}  // namespace shape
