#include "libshape/deform/deform_preset.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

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
    // cost about as much as the 100 steps (docs/pipeline.md, presets).
    o.surface_views = 24;
    o.surface_resolution = 256;
    o.repeat_below_iou = 0.0;  // a smoke run's cost stays fixed
    return o;
  }
  // Stages given one by one are the whole schedule: no thin stages, restarts or clean descent unless asked
  // for (--thin-stages, --thin-restarts, --thin-polish-steps). Short test and smoke schedules end their
  // rounds below repeat_below_iou and would otherwise take the whole thin path at several times the cost.
  o.stages.clear();
  o.thin_stages.clear();
  o.thin_restarts = 0;
  o.thin_polish_steps = 0;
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

DeformOptions rescale_schedule(const DeformOptions& options, int final_resolution, int total_iterations) {
  if (final_resolution < 0)
    throw Error("final resolution " + std::to_string(final_resolution) +
                ": expected >= 0 (0: the schedule's)");
  if (total_iterations < 0)
    throw Error("total iterations " + std::to_string(total_iterations) +
                ": expected >= 0 (0: the schedule's)");
  DeformOptions d = options;
  if (d.stages.empty()) throw Error("schedule has no stage to rescale");
  if (final_resolution > 0) {
    const double f = static_cast<double>(final_resolution) / d.stages.back().resolution;
    std::vector<DeformStage*> all;
    for (auto& s : d.stages) all.push_back(&s);
    for (auto& s : d.thin_stages) all.push_back(&s);
    for (DeformStage* stage : all) {
      DeformStage& s = *stage;
      const long r = std::max(4L, std::lround(s.resolution * f));
      if (r > 4096)
        throw Error("final resolution " + std::to_string(final_resolution) + ": a stage would render at " +
                    std::to_string(r) + "², beyond 4096²");
      s.resolution = static_cast<int>(r);
      s.sigma /= f * f;
    }
  }
  if (total_iterations > 0) {
    long total = 0;
    for (const auto& s : d.stages) total += s.iterations;
    const size_t n = d.stages.size();
    int left = total_iterations;
    for (size_t i = 0; i < n; ++i) {
      const double share = total > 0 ? static_cast<double>(d.stages[i].iterations) / total : 1.0 / n;
      const int steps = i + 1 == n ? left : static_cast<int>(std::lround(total_iterations * share));
      d.stages[i].iterations = std::min(steps, left);
      left -= d.stages[i].iterations;
    }
    // The thin stages keep their proportion to the schedule.
    for (auto& s : d.thin_stages)
      s.iterations =
          total > 0
              ? static_cast<int>(std::lround(s.iterations * static_cast<double>(total_iterations) / total))
              : s.iterations;
  }
  return d;
}

}  // namespace shape
