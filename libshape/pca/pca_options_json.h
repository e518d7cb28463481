#pragma once
// The JSON record of the PCA's options, as `shapekit build` records them in its manifest and hashes them
// into the pca step's cache key. Keys are the field names; from_json throws nlohmann's exceptions on a
// missing key or a wrong type.
#include <nlohmann/json.hpp>

#include "libshape/pca/pca.h"

namespace shape {

NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PcaOptions, max_components, explained_variance)

}  // namespace shape
