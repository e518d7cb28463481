#include "libshape/deform/deform_preset.h"

#include <sstream>

#include "libshape/core/error.h"

namespace shape {

namespace {

DeformOptions named_preset(const std::string& text) {
  if (text == "default") return DeformOptions();
  if (text == "reference") return reference_deform_options();
  DeformOptions o;
  if (text == "quick") {
    o.views = 12;
    o.stages = {{32, 4e-4, 60}, {64, 1e-4, 40}};
    // The 3D term's outer surface at the schedule's own coarseness: the default 100 views at 512² would
    // cost as much as the 100 steps.
    o.surface_views = 24;
    o.surface_resolution = 256;
    o.repeat_below_iou = 0.0;  // a smoke run's cost stays fixed
    return o;
  }
  o.stages.clear();
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    DeformStage s;
    char c1 = 0, c2 = 0;
    std::stringstream one(item);
    if (!(one >> s.resolution >> c1 >> s.sigma >> c2 >> s.iterations) || c1 != ':' || c2 != ':' ||
        !one.eof() || s.resolution < 1 || !(s.sigma > 0) || s.iterations < 0)
      throw Error("schedule '" + text + "': expected quick, default, reference or RES:SIGMA:ITERS[,...]");
    o.stages.push_back(s);
  }
  if (o.stages.empty() || text.back() == ',')
    throw Error("schedule '" + text + "': expected quick, default, reference or RES:SIGMA:ITERS[,...]");
  return o;
}

}  // namespace

DeformOptions deform_preset(const std::string& text, bool symmetry) {
  DeformOptions o = named_preset(text);
  if (!symmetry) {
    if (o.views == DeformOptions().views) o.views = 32;
    o.symmetry = false;
  }
  return o;
}

}  // namespace shape
