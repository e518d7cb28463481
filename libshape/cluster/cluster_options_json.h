#pragma once
// The JSON record of the clustering's options, as `shapekit build` records them in its manifest and hashes
// them into the cluster step's cache key: {"k", "restarts", "seed", "max_iterations", "normalization"}
// (KMeansOptions' fields beside k, flat). from_json throws nlohmann's exceptions on a missing key or a wrong
// type, shape::Error on an unknown normalization.
#include <nlohmann/json.hpp>

#include "libshape/cluster/clustering.h"

namespace shape {

inline void to_json(nlohmann::json& j, const ClusterOptions& o) {
  j = {{"k", o.k},
       {"restarts", o.kmeans.restarts},
       {"seed", o.kmeans.seed},
       {"max_iterations", o.kmeans.max_iterations},
       {"normalization", to_string(o.normalization)}};
}

inline void from_json(const nlohmann::json& j, ClusterOptions& o) {
  j.at("k").get_to(o.k);
  j.at("restarts").get_to(o.kmeans.restarts);
  j.at("seed").get_to(o.kmeans.seed);
  j.at("max_iterations").get_to(o.kmeans.max_iterations);
  o.normalization = parse_shape_normalization(j.at("normalization").get<std::string>());
}

}  // namespace shape
