#pragma once
// Hard-view mining for the thin-part stages: the training views whose hard silhouettes currently disagree
// most with their targets are drawn at every step, the rest of each step's views as before. Thin parts
// lose IoU in a few directions (wings edge-on, docs/conversion.md "Thin parts", fourth round), which a
// uniform draw visits only now and then.
#include <vector>

namespace shape {

struct HardViewOptions {
  // Every `interval` steps of each thin stage (from its first step) the rendered training views are
  // ranked by their hard-silhouette IoU at the stage's resolution; 0: off, every view drawn alike.
  int interval = 0;
  // Of each step's views, round(share × views per step) (at least 1 while on) are the worst ranked, the
  // others drawn as without mining. In (0, 1].
  double share = 0.5;
};

// Throws shape::Error when interval < 0 or share is not in (0, 1].
void validate_hard_view_options(const HardViewOptions& options);

// The indices of the `count` smallest scores, smallest first, ties by the lower index (count is clamped
// to scores' size). Throws shape::Error when count < 0 or a score is NaN.
std::vector<int> hardest_views(const std::vector<double>& scores, int count);

// A step's views: all of `hard`, then those of `drawn` not in `hard`, in order, until `batch` views (or
// `drawn` runs out). Throws shape::Error when batch < hard's size.
std::vector<int> mix_views(const std::vector<int>& hard, const std::vector<int>& drawn, int batch);

}  // namespace shape
