#include "libshape/deform/view_selection.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "libshape/core/error.h"
#include "libshape/render/camera.h"

namespace shape {

void validate_thin_view_selection(const ThinViewSelection& o) {
  if (o.hard_view_interval < 0)
    throw Error("deform: thin hard-view interval must be ≥ 0, got " + std::to_string(o.hard_view_interval));
  if (!(o.hard_view_share > 0 && o.hard_view_share <= 1))
    throw Error("deform: thin hard-view share must be in (0, 1], got " + std::to_string(o.hard_view_share));
  if (o.horizon_views < 0)
    throw Error("deform: thin horizon views must be ≥ 0, got " + std::to_string(o.horizon_views));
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

std::vector<Camera> horizon_cameras(int n, double distance, double viewing_angle_deg) {
  if (n < 1) throw Error("horizon_cameras: need at least one camera, got " + std::to_string(n));
  std::vector<Camera> cams;
  for (int k = 0; k < n; ++k) {
    const double azimuth = 360.0 * k / n;
    cams.push_back(look_at_camera(distance, 0.0, azimuth > 180 ? azimuth - 360 : azimuth, viewing_angle_deg));
  }
  return cams;
}

}  // namespace shape
