#pragma once
// The JSON record of a conversion's parameters: what `shapekit deform` writes beside each mesh and what
// `shapekit build` records in its manifest and hashes into its conversion cache keys. Every field of
// DeformOptions must appear here, or changing it would reuse conversions made without it.
#include <nlohmann/json.hpp>

#include "libshape/deform/deform_to_template.h"

namespace shape {

nlohmann::json deform_options_to_json(const DeformOptions& options);

}  // namespace shape
