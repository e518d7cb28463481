#include "libshape/render/soft_rasterize.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "libshape/core/error.h"

namespace shape {
namespace {

constexpr double kNearDepth = 1e-9;

// Normalized image coordinates of every vertex and, for the backward pass, their Jacobian w.r.t. the
// world position (2×3, rows u and v).
struct Projection {
  Eigen::MatrixXd uv;                                  // n×2
  std::vector<Eigen::Matrix<double, 2, 3>> jacobian;   // empty unless requested
  std::vector<char> in_front;
};

Projection project(const Eigen::MatrixXd& V, const Camera& cam, bool with_jacobian) {
  Projection p;
  const Eigen::Index n = V.rows();
  p.uv.resize(n, 2);
  p.in_front.assign(static_cast<size_t>(n), 0);
  if (with_jacobian) p.jacobian.resize(static_cast<size_t>(n));
  const double t = cam.tan_half_fov;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d c = cam.R * (V.row(i).transpose() - cam.eye);
    if (!(c.z() > kNearDepth)) continue;
    p.in_front[static_cast<size_t>(i)] = 1;
    const double iz = 1.0 / (c.z() * t);
    p.uv(i, 0) = c.x() * iz;
    p.uv(i, 1) = c.y() * iz;
    if (with_jacobian) {
      // d(u, v)/dc, then through c = R (p − eye).
      Eigen::Matrix<double, 2, 3> dc;
      dc << iz, 0, -c.x() * iz / c.z(), 0, iz, -c.y() * iz / c.z();
      p.jacobian[static_cast<size_t>(i)] = dc * cam.R;
    }
  }
  return p;
}

// What one (pixel, face) pair contributes: x = δ d²/σ and, for the gradient, the nearest edge's endpoints
// (corner indices 0..2), the parameter t of the nearest point q on it and p − q.
struct Pair {
  int pixel;
  double x;
  int corner0, corner1;
  double t, rx, ry;
  bool inside;
};

void check_inputs(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const SoftRasterSettings& s) {
  if (s.width < 1 || s.height < 1) throw Error("soft_rasterize: image size must be positive");
  if (!(s.sigma > 0)) throw Error("soft_rasterize: sigma must be positive, got " + std::to_string(s.sigma));
  if (!(s.cull_eps > 0 && s.cull_eps < 0.5))
    throw Error("soft_rasterize: cull_eps must be in (0, 0.5), got " + std::to_string(s.cull_eps));
  if (V.cols() != 3) throw Error("soft_rasterize: V must be n×3");
  if (F.cols() != 3) throw Error("soft_rasterize: F must be m×3");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw Error("soft_rasterize: a face index is out of range");
}

// Calls visit(face, Pair) for every pair not culled, faces in order, pixels row by row.
template <class Visit>
void for_each_pair(const Projection& P, const Eigen::MatrixXi& F, const SoftRasterSettings& s, Visit&& visit) {
  const double cull_d2 = s.sigma * std::log((1.0 - s.cull_eps) / s.cull_eps);
  const double r = std::sqrt(cull_d2);
  const int W = s.width, H = s.height;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int idx[3] = {F(f, 0), F(f, 1), F(f, 2)};
    if (!P.in_front[idx[0]] || !P.in_front[idx[1]] || !P.in_front[idx[2]]) continue;
    double px[3], py[3];
    for (int k = 0; k < 3; ++k) px[k] = P.uv(idx[k], 0), py[k] = P.uv(idx[k], 1);
    double ex[3], ey[3], inv_len2[3];
    for (int k = 0; k < 3; ++k) {
      const int k1 = (k + 1) % 3;
      ex[k] = px[k1] - px[k];
      ey[k] = py[k1] - py[k];
      const double l2 = ex[k] * ex[k] + ey[k] * ey[k];
      inv_len2[k] = l2 > 0 ? 1.0 / l2 : 0.0;
    }
    const double area2 = ex[0] * (py[2] - py[0]) - ey[0] * (px[2] - px[0]);
    const double umin = std::min({px[0], px[1], px[2]}) - r, umax = std::max({px[0], px[1], px[2]}) + r;
    const double vmin = std::min({py[0], py[1], py[2]}) - r, vmax = std::max({py[0], py[1], py[2]}) + r;
    // Pixel x has centre u = (2x + 1)/W − 1; row y has v = 1 − (2y + 1)/H.
    const int x0 = std::max(0, static_cast<int>(std::ceil(((umin + 1) * W - 1) * 0.5)));
    const int x1 = std::min(W - 1, static_cast<int>(std::floor(((umax + 1) * W - 1) * 0.5)));
    const int y0 = std::max(0, static_cast<int>(std::ceil(((1 - vmax) * H - 1) * 0.5)));
    const int y1 = std::min(H - 1, static_cast<int>(std::floor(((1 - vmin) * H - 1) * 0.5)));
    for (int y = y0; y <= y1; ++y) {
      const double v = 1.0 - (2.0 * y + 1.0) / H;
      for (int x = x0; x <= x1; ++x) {
        const double u = (2.0 * x + 1.0) / W - 1.0;
        double best = INFINITY, bt = 0, brx = 0, bry = 0;
        int bk = 0;
        bool inside = area2 != 0;
        for (int k = 0; k < 3; ++k) {
          const double qx = u - px[k], qy = v - py[k];
          if (area2 * (ex[k] * qy - ey[k] * qx) < 0) inside = false;
          const double t = std::clamp((qx * ex[k] + qy * ey[k]) * inv_len2[k], 0.0, 1.0);
          const double rx = qx - t * ex[k], ry = qy - t * ey[k];
          const double d2 = rx * rx + ry * ry;
          if (d2 < best) best = d2, bt = t, brx = rx, bry = ry, bk = k;
        }
        if (!inside && best > cull_d2) continue;
        visit(f, Pair{y * W + x, (inside ? best : -best) / s.sigma, bk, (bk + 1) % 3, bt, brx, bry, inside});
      }
    }
  }
}

double softplus(double x) { return std::max(x, 0.0) + std::log1p(std::exp(-std::abs(x))); }
double sigmoid(double x) { return x >= 0 ? 1.0 / (1.0 + std::exp(-x)) : std::exp(x) / (1.0 + std::exp(x)); }

}  // namespace

SoftSilhouette soft_rasterize(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                              const SoftRasterSettings& settings) {
  check_inputs(V, F, settings);
  const Projection P = project(V, camera, false);
  SoftSilhouette out;
  out.width = settings.width;
  out.height = settings.height;
  const size_t npix = static_cast<size_t>(settings.width) * settings.height;
  out.log_transmittance.assign(npix, 0.0);
  for_each_pair(P, F, settings, [&](Eigen::Index, const Pair& q) { out.log_transmittance[q.pixel] -= softplus(q.x); });
  out.alpha.resize(npix);
  for (size_t i = 0; i < npix; ++i) out.alpha[i] = -std::expm1(out.log_transmittance[i]);
  return out;
}

void soft_rasterize_backward(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                             const SoftRasterSettings& settings, const SoftSilhouette& forward,
                             const std::vector<double>& dL_dalpha, Eigen::MatrixXd& dL_dV) {
  check_inputs(V, F, settings);
  const size_t npix = static_cast<size_t>(settings.width) * settings.height;
  if (forward.width != settings.width || forward.height != settings.height || forward.log_transmittance.size() != npix)
    throw Error("soft_rasterize_backward: the forward result does not match the settings");
  if (dL_dalpha.size() != npix) throw Error("soft_rasterize_backward: dL/dA must have one value per pixel");
  if (dL_dV.rows() != V.rows() || dL_dV.cols() != 3) throw Error("soft_rasterize_backward: dL/dV must be n×3");
  const Projection P = project(V, camera, true);
  // dL/dx_ij = dL/dA_i · (1 − A_i) · D_ij; the per-pixel factor first.
  std::vector<double> g(npix);
  for (size_t i = 0; i < npix; ++i) g[i] = dL_dalpha[i] * std::exp(forward.log_transmittance[i]);
  Eigen::MatrixXd g_uv = Eigen::MatrixXd::Zero(V.rows(), 2);
  const double inv_sigma = 1.0 / settings.sigma;
  for_each_pair(P, F, settings, [&](Eigen::Index f, const Pair& q) {
    const double gi = g[q.pixel];
    if (gi == 0) return;
    // x = δ d²/σ with d² = |p − q|², q = a + t (b − a) the nearest point of edge (a, b): at the optimal
    // t, ∂d²/∂a = −2 (1 − t)(p − q) and ∂d²/∂b = −2 t (p − q), clamped or not.
    const double gx = gi * sigmoid(q.x) * (q.inside ? inv_sigma : -inv_sigma) * -2.0;
    const int a = F(f, q.corner0), b = F(f, q.corner1);
    g_uv(a, 0) += gx * (1 - q.t) * q.rx;
    g_uv(a, 1) += gx * (1 - q.t) * q.ry;
    g_uv(b, 0) += gx * q.t * q.rx;
    g_uv(b, 1) += gx * q.t * q.ry;
  });
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (P.in_front[static_cast<size_t>(i)]) dL_dV.row(i) += g_uv.row(i) * P.jacobian[static_cast<size_t>(i)];
}

}  // namespace shape
