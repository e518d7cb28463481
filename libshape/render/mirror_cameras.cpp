#include "libshape/render/mirror_cameras.h"

#include <algorithm>
#include <cmath>

#include "libshape/core/error.h"

namespace shape {
namespace {

constexpr double kPi = 3.14159265358979323846;

bool same_camera(const Camera& a, const Camera& b, double tolerance) {
  const double scale = std::max(1.0, a.eye.norm());
  return (a.eye - b.eye).norm() <= tolerance * scale && (a.R - b.R).cwiseAbs().maxCoeff() <= tolerance &&
         std::abs(a.tan_half_fov - b.tan_half_fov) <= tolerance * std::abs(a.tan_half_fov);
}

}  // namespace

Camera mirror_camera(const Camera& c) {
  Camera m = c;
  m.eye.x() = -c.eye.x();
  // R' = D·R·M with D = M = diag(−1, 1, 1): column 0 of R flips sign, then row 0 does.
  m.R.col(0) = -c.R.col(0);
  m.R.row(0) = -m.R.row(0);
  return m;
}

std::vector<Camera> mirror_paired_sphere_cameras(int n, double distance, double viewing_angle_deg,
                                                 double phase) {
  if (n < 1) throw Error("need at least one camera, got " + std::to_string(n));
  if (!(distance > 0)) throw Error("camera distance must be positive, got " + std::to_string(distance));
  const int m = n / 2;
  const double inv_golden = (std::sqrt(5.0) - 1.0) / 2.0;
  std::vector<Camera> cams;
  cams.reserve(static_cast<size_t>(n));
  for (int k = 0; k < m; ++k) {
    const double y = 1.0 - 2.0 * (k + 0.5) / m;
    const double r = std::sqrt(std::max(0.0, 1.0 - y * y));
    const double u = std::fmod((k + 0.5) * inv_golden + phase, 1.0);
    const double theta = kPi * (u - 0.5);  // in (−90°, 90°): x = r cos θ > 0
    // look_at_camera's angles: eye = d (cos e sin a, sin e, −cos e cos a).
    const Eigen::Vector3d eye(r * std::cos(theta), y, r * std::sin(theta));
    const double elevation = std::asin(std::clamp(eye.y(), -1.0, 1.0)) * 180.0 / kPi;
    const double azimuth = std::atan2(eye.x(), -eye.z()) * 180.0 / kPi;
    const Camera c = look_at_camera(distance, elevation, azimuth, viewing_angle_deg);
    cams.push_back(c);
    cams.push_back(mirror_camera(c));
  }
  if (n % 2 == 1) cams.push_back(look_at_camera(distance, 0.0, 180.0, viewing_angle_deg));
  return cams;
}

std::vector<int> mirror_camera_partners(const std::vector<Camera>& cameras, double tolerance) {
  const int n = static_cast<int>(cameras.size());
  std::vector<int> partner(n, -1);
  for (int i = 0; i < n; ++i) {
    if (partner[i] >= 0) continue;
    const Camera m = mirror_camera(cameras[i]);
    if (same_camera(m, cameras[i], tolerance)) {
      partner[i] = i;
      continue;
    }
    for (int j = i + 1; j < n; ++j)
      if (partner[j] < 0 && same_camera(m, cameras[j], tolerance)) {
        partner[i] = j;
        partner[j] = i;
        break;
      }
  }
  return partner;
}

}  // namespace shape
