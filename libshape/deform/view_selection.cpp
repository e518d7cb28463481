#include "libshape/deform/view_selection.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "libshape/core/error.h"

namespace shape {

void validate_hard_view_options(const HardViewOptions& o) {
  if (o.interval < 0)
    throw Error("deform: thin hard-view interval must be ≥ 0, got " + std::to_string(o.interval));
  if (!(o.share > 0 && o.share <= 1))
    throw Error("deform: thin hard-view share must be in (0, 1], got " + std::to_string(o.share));
}

std::vector<int> hardest_views(const std::vector<double>& scores, int count) {
  if (count < 0) throw Error("hardest_views: count must be ≥ 0, got " + std::to_string(count));
  for (double s : scores)
    if (std::isnan(s)) throw Error("hardest_views: a score is NaN");
  std::vector<int> order(scores.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] < scores[b]; });
  order.resize(std::min(order.size(), static_cast<size_t>(count)));
  return order;
}

std::vector<int> mix_views(const std::vector<int>& hard, const std::vector<int>& drawn, int batch) {
  if (batch < static_cast<int>(hard.size()))
    throw Error("mix_views: batch " + std::to_string(batch) + " is smaller than the " +
                std::to_string(hard.size()) + " hard views");
  std::vector<int> out = hard;
  for (int v : drawn) {
    if (static_cast<int>(out.size()) >= batch) break;
    if (std::find(hard.begin(), hard.end(), v) == hard.end()) out.push_back(v);
  }
  return out;
}

}  // namespace shape
