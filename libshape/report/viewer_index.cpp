#include "libshape/report/viewer_index.h"

#include "libshape/core/error.h"
#include "libshape/core/json_util.h"

namespace shape {

void to_json(nlohmann::json& j, const ViewerCluster& c) {
  j = {{"index", c.index},
       {"components", c.components},
       {"sigma", numbers_or_null(c.sigma)},
       {"members", c.members},
       {"variance_ratio", numbers_or_null(c.variance_ratio)},
       {"loo_mm", number_or_null(c.loo_mm)}};
}

void to_json(nlohmann::json& j, const ViewerOverview& o) {
  j = {{"method", o.method}, {"variance_ratio", numbers_or_null(o.variance_ratio)}};
}

void to_json(nlohmann::json& j, const ViewerKeypoints& k) {
  j = {{"names", k.names},   {"landmark", k.landmark},           {"top", k.top},
       {"votes", k.votes},   {"margin", k.margin},               {"cars_labelled", k.cars_labelled},
       {"confidence", numbers_or_null(k.confidence)},            {"flip_pairs", k.flip_pairs}};
}

void to_json(nlohmann::json& j, const ViewerCars& c) {
  const std::size_t n = c.name.size();
  for (std::size_t size : {c.cluster.size(), c.iou.size(), c.chamfer_mm.size(), c.loo_mm.size(),
                           c.flipped_faces.size(), c.self_intersections.size(), c.file.size(), c.xy.size() / 2})
    if (size != n || c.xy.size() % 2)
      throw Error("viewer index: the per-car arrays differ in length (" + std::to_string(n) + " names)");
  j = {{"name", c.name},
       {"cluster", c.cluster},
       {"iou", numbers_or_null(c.iou)},
       {"chamfer_mm", numbers_or_null(c.chamfer_mm)},
       {"loo_mm", numbers_or_null(c.loo_mm)},
       {"flipped_faces", c.flipped_faces},
       {"self_intersections", c.self_intersections},
       {"file", c.file},
       {"xy", numbers_or_null(c.xy)}};
}

void to_json(nlohmann::json& j, const ViewerIndex& i) {
  j = {{"format", i.format},     {"bundle", i.bundle},     {"version", i.version},   {"created", i.created},
       {"frame", i.frame},       {"vertices", i.vertices}, {"faces", i.faces},       {"clusters", i.clusters},
       {"cars", i.cars},         {"overview", i.overview}, {"keypoints", i.keypoints}, {"problems", i.problems}};
}

}  // namespace shape
