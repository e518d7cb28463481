#include "libshape/eval/view_iou.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "libshape/core/error.h"

namespace shape {

std::vector<ViewIoU> view_ious(const std::vector<Camera>& cameras, const Eigen::Vector3d& centre,
                               const std::vector<SilhouetteOverlap>& overlaps) {
  if (cameras.size() != overlaps.size())
    throw Error("view_ious: " + std::to_string(cameras.size()) + " cameras but " +
                std::to_string(overlaps.size()) + " overlaps");
  constexpr double kDeg = 180.0 / M_PI;
  std::vector<ViewIoU> out(cameras.size());
  for (size_t v = 0; v < cameras.size(); ++v) {
    const SilhouetteOverlap& o = overlaps[v];
    const long n = o.both + o.only_a + o.only_b;
    if (n <= 0) throw Error("view_ious: view " + std::to_string(v) + " covers no pixel");
    const Eigen::Vector3d d = cameras[v].eye - centre;
    const double r = d.norm();
    if (!(r > 0)) throw Error("view_ious: the eye of view " + std::to_string(v) + " is at the centre");
    ViewIoU& w = out[v];
    w.view = static_cast<int>(v);
    w.elevation_deg = std::asin(std::clamp(d.y() / r, -1.0, 1.0)) * kDeg;
    w.azimuth_deg = std::atan2(d.x(), 0.0 - d.z()) * kDeg;  // 0 − z: the azimuth straight above or below is 0
    if (w.azimuth_deg == -180.0) w.azimuth_deg = 180.0;
    w.union_pixels = n;
    w.iou = static_cast<double>(o.both) / static_cast<double>(n);
    w.false_positive_share = static_cast<double>(o.only_a) / static_cast<double>(n);
    w.false_negative_share = static_cast<double>(o.only_b) / static_cast<double>(n);
  }
  return out;
}

}  // namespace shape
