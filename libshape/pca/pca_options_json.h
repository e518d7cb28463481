#pragma once
// The JSON record of the PCA's options, as `shapekit build` records them in its manifest and hashes them
// into the pca step's cache key: {"max_components", "explained_variance", "shrinkage"}. from_json throws
// nlohmann's exceptions on a missing key or a wrong type, except "shrinkage": a record written before it
// existed has none and meant 0 (each cluster's PCA on its own).
#include <nlohmann/json.hpp>

#include "libshape/pca/pca.h"

namespace shape {

inline void to_json(nlohmann::json& j, const PcaOptions& o) {
  j = {{"max_components", o.max_components},
       {"explained_variance", o.explained_variance},
       {"shrinkage", o.shrinkage}};
}

inline void from_json(const nlohmann::json& j, PcaOptions& o) {
  j.at("max_components").get_to(o.max_components);
  j.at("explained_variance").get_to(o.explained_variance);
  o.shrinkage = j.contains("shrinkage") ? j.at("shrinkage").get<double>() : 0.0;
}

}  // namespace shape
