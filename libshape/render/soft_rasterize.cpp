#include "libshape/render/soft_rasterize.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "libshape/core/error.h"
#include "libshape/render/soft_rasterize_simd.h"

namespace shape {
namespace {

constexpr double kNearDepth = 1e-9;

// Normalized image coordinates of every vertex and, for the backward pass, their Jacobian w.r.t. the
// world position (2×3, rows u and v).
struct Projection {
  Eigen::MatrixXd uv;                                 // n×2
  std::vector<Eigen::Matrix<double, 2, 3>> jacobian;  // empty unless requested
  std::vector<char> in_front;
};

// Into `p`, reusing its buffers (every view of every step projects).
void project(const Eigen::MatrixXd& V, const Camera& cam, bool with_jacobian, Projection& p) {
  const Eigen::Index n = V.rows();
  p.uv.resize(n, 2);
  p.in_front.assign(static_cast<size_t>(n), 0);
  if (with_jacobian) p.jacobian.resize(static_cast<size_t>(n));
  const double t = cam.tan_half_fov;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d x(V(i, 0), V(i, 1), V(i, 2));
    const Eigen::Vector3d c = cam.R * (x - cam.eye);
    if (!(c.z() > kNearDepth)) {
      p.uv.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      continue;
    }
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
}

// Per thread and reused (the optimization renders thousands of views, several at once). Behind calls: GCC
// otherwise recomputes a thread_local's address (a call, in a shared library) at its uses in loops.
[[gnu::noinline]] Projection& forward_projection() {
  thread_local Projection p;
  return p;
}
struct BackwardScratch {
  Projection projection;
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> g_uv;  // dL/d(u, v) per vertex
};
[[gnu::noinline]] BackwardScratch& backward_scratch() {
  thread_local BackwardScratch s;
  return s;
}

}  // namespace

namespace detail {

bool setup_face(const FaceList& faces, size_t j, const RasterConstants& c, RasterFace& f) {
  const double r = c.r;
  const int W = c.width, H = c.height;
  f.idx[0] = faces.a[j], f.idx[1] = faces.b[j], f.idx[2] = faces.c[j];
  for (int k = 0; k < 3; ++k)
    if (!faces.in_front[f.idx[k]]) return false;
  for (int k = 0; k < 3; ++k) f.px[k] = faces.u[f.idx[k]], f.py[k] = faces.v[f.idx[k]];
  for (int k = 0; k < 3; ++k) {
    const int k1 = (k + 1) % 3;
    f.ex[k] = f.px[k1] - f.px[k];
    f.ey[k] = f.py[k1] - f.py[k];
    const double l2 = f.ex[k] * f.ex[k] + f.ey[k] * f.ey[k];
    f.inv_len2[k] = l2 > 0 ? 1.0 / l2 : 0.0;
  }
  const double area2 = f.ex[0] * (f.py[2] - f.py[0]) - f.ey[0] * (f.px[2] - f.px[0]);
  // A degenerate face has no inside; its pixels take the segment distances of all three edges.
  f.degenerate = !(area2 != 0) || !std::isfinite(area2);
  for (int k = 0; k < 3; ++k)
    f.nscale[k] = f.degenerate ? 0.0 : std::copysign(std::sqrt(f.inv_len2[k]), area2);
  const double umin = std::min({f.px[0], f.px[1], f.px[2]}) - r,
               umax = std::max({f.px[0], f.px[1], f.px[2]}) + r;
  const double vmin = std::min({f.py[0], f.py[1], f.py[2]}) - r,
               vmax = std::max({f.py[0], f.py[1], f.py[2]}) + r;
  // Pixel x has centre u = (2x + 1)/W − 1; row y has v = 1 − (2y + 1)/H.
  f.x0 = std::max(0, static_cast<int>(std::ceil(((umin + 1) * W - 1) * 0.5)));
  f.x1 = std::min(W - 1, static_cast<int>(std::floor(((umax + 1) * W - 1) * 0.5)));
  f.y0 = std::max(0, static_cast<int>(std::ceil(((1 - vmax) * H - 1) * 0.5)));
  f.y1 = std::min(H - 1, static_cast<int>(std::floor(((1 - vmin) * H - 1) * 0.5)));
  return f.x0 <= f.x1 && f.y0 <= f.y1;
}

}  // namespace detail

namespace {

// The reference forward pass, one pixel at a time: soft_forward_simd's contract (soft_rasterize_simd.h) but
// for log_t += −max(x, 0) and prods *= 1 + e^−|x| (in double, the per-pixel logs taken by the caller).
void soft_forward_scalar(const detail::RasterFace* faces, size_t count, const detail::RasterConstants& c,
                         double* log_t, double* prods, SoftPairs& pairs) {
  const int W = c.width, H = c.height;
  const double r = c.r;
  size_t n = pairs.count;
  for (size_t j = 0; j < count; ++j) {
    const detail::RasterFace& pf = faces[j];
    detail::reserve_pairs(
        pairs, n + static_cast<size_t>(pf.x1 - pf.x0 + 1) * static_cast<size_t>(pf.y1 - pf.y0 + 1));
    for (int y = pf.y0; y <= pf.y1; ++y) {
      const double v = 1.0 - (2.0 * y + 1.0) / H;
      for (int x = pf.x0; x <= pf.x1; ++x) {
        const double u = (2.0 * x + 1.0) / W - 1.0;
        const int pixel = y * W + x;
        double sd[3];
        bool far = false;
        for (int k = 0; k < 3; ++k) {
          sd[k] = (pf.ex[k] * (v - pf.py[k]) - pf.ey[k] * (u - pf.px[k])) * pf.nscale[k];
          far |= sd[k] < -r;  // the face lies in the half-plane s_k ≥ 0: farther than r
        }
        if (far) continue;
        bool inside = !pf.degenerate, deep = !pf.degenerate;
        for (int k = 0; k < 3; ++k) inside &= sd[k] >= 0, deep &= sd[k] > r;
        if (deep) {  // D > 1 − cull_eps, clamped there: no gradient, no pair
          log_t[pixel] += c.log_eps;
          continue;
        }
        // Nearest boundary point: inside, the foot on the nearest edge line (it lies on that segment);
        // outside, on a segment whose half-plane the pixel violates.
        double best = INFINITY;
        int bk = 0;
        for (int k = 0; k < 3; ++k) {
          if (!pf.degenerate && !inside && sd[k] >= 0) continue;
          const double qx = u - pf.px[k], qy = v - pf.py[k];
          double t = (qx * pf.ex[k] + qy * pf.ey[k]) * pf.inv_len2[k];
          if (!inside) t = std::clamp(t, 0.0, 1.0);
          const double rx = qx - t * pf.ex[k], ry = qy - t * pf.ey[k];
          const double d2 = inside ? sd[k] * sd[k] : rx * rx + ry * ry;
          if (d2 < best) best = d2, bk = k;
        }
        if (!inside && best > c.cull_d2) continue;
        const double xs = (inside ? best : -best) * c.inv_sigma;
        const double e = std::exp(-std::abs(xs));
        double& prod = prods[pixel];
        log_t[pixel] -= std::max(xs, 0.0);
        prod *= 1.0 + e;
        if (prod > 1e300) log_t[pixel] -= std::log(prod), prod = 1.0;
        pairs.pixel[n] = pixel;
        pairs.a[n] = pf.idx[bk];
        pairs.b[n] = pf.idx[(bk + 1) % 3];
        pairs.w[n] = (xs >= 0 ? 1.0 / (1.0 + e) : e / (1.0 + e)) * (inside ? c.inv_sigma : -c.inv_sigma);
        ++n;
      }
    }
  }
  pairs.count = n;
}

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

}  // namespace

SoftSilhouette soft_rasterize(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                              const SoftRasterSettings& settings) {
  SoftSilhouette out;
  soft_rasterize(V, F, camera, settings, out);
  return out;
}

void soft_rasterize(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                    const SoftRasterSettings& s, SoftSilhouette& out) {
  check_inputs(V, F, s);
  Projection& P = forward_projection();
  project(V, camera, false, P);
  out.vertices = V.rows();
  out.width = s.width;
  out.height = s.height;
  out.path = s.path;
  const int W = s.width, H = s.height;
  const size_t npix = static_cast<size_t>(W) * H;
  detail::RasterConstants c;
  c.width = W, c.height = H;
  c.cull_d2 = s.sigma * std::log((1.0 - s.cull_eps) / s.cull_eps);
  c.r = std::sqrt(c.cull_d2), c.inv_sigma = 1.0 / s.sigma, c.log_eps = std::log(s.cull_eps);
  const detail::FaceList list{
      F.col(0).data(), F.col(1).data(),        F.col(2).data(),  static_cast<size_t>(F.rows()),
      P.uv.data(),     P.uv.data() + V.rows(), P.in_front.data()};

  out.log_transmittance.assign(npix, 0.0);
  out.pairs.count = 0;
  if (s.path == SoftRasterPath::Scalar) {
    // log(1 − D) = −max(x, 0) − log(1 + e^−|x|): the first terms are summed, the second multiplied per
    // pixel (factors in (1, 2]) and logged once, folding the product into the sum before it could overflow.
    thread_local std::vector<detail::RasterFace> faces;
    faces.resize(list.count);
    size_t count = 0;
    for (size_t f = 0; f < list.count; ++f) count += detail::setup_face(list, f, c, faces[count]);
    std::vector<double>& prods = out.alpha;  // the running product Π(1 + e^−|x|) until the end
    prods.assign(npix, 1.0);
    soft_forward_scalar(faces.data(), count, c, out.log_transmittance.data(), prods.data(), out.pairs);
    for (size_t i = 0; i < npix; ++i) {
      if (prods[i] != 1.0) out.log_transmittance[i] -= std::log(prods[i]);
      out.alpha[i] = out.log_transmittance[i] == 0 ? 0.0 : -std::expm1(out.log_transmittance[i]);
    }
  } else {
    out.alpha.resize(npix);
    detail::soft_forward_simd(list, c, out.log_transmittance.data(), out.pairs);
    detail::soft_finalize_simd(npix, out.log_transmittance.data(), out.alpha.data());
  }
}

void accumulate_soft_rasterize_backward(const Eigen::MatrixXd& V, const Camera& camera,
                                        const SoftSilhouette& forward, const std::vector<double>& dL_dalpha,
                                        Eigen::MatrixXd& dL_dV) {
  if (V.cols() != 3) throw Error("accumulate_soft_rasterize_backward: V must be n×3");
  if (dL_dalpha.size() != forward.log_transmittance.size())
    throw Error("accumulate_soft_rasterize_backward: dL/dA must have one value per pixel");
  if (dL_dV.rows() != V.rows() || dL_dV.cols() != 3)
    throw Error("accumulate_soft_rasterize_backward: dL/dV must be n×3");
  if (V.rows() != forward.vertices)
    throw Error("accumulate_soft_rasterize_backward: V does not match the forward pass");
  BackwardScratch& scratch = backward_scratch();
  Projection& P = scratch.projection;
  auto& g_uv = scratch.g_uv;
  project(V, camera, true, P);
  const SoftPairs& q = forward.pairs;
  const int W = forward.width, H = forward.height;
  g_uv.setZero(V.rows(), 2);
  if (forward.path == SoftRasterPath::Simd) {
    detail::soft_backward_simd(q, W, H, P.uv.data(), P.uv.data() + V.rows(), dL_dalpha.data(),
                               forward.alpha.data(), g_uv.data());
  } else {
    for (size_t j = 0; j < q.count; ++j) {
      // dL/dd² = dL/dA · (1 − A) · D·δ/σ; 1 − A from A rather than as exp(log(1 − A)) saves an exp per
      // pixel and differs by less than 1e-16.
      const size_t p = static_cast<size_t>(q.pixel[j]);
      const double g = dL_dalpha[p] * (1.0 - forward.alpha[p]);
      if (g == 0) continue;
      // The nearest point q = a + t (b − a) of the pixel centre p on the segment (for an inside pixel the
      // foot on the nearest edge line, which lies on the segment); at the optimal t, clamped or not,
      // ∂d²/∂a = −2 (1 − t)(p − q) and ∂d²/∂b = −2 t (p − q).
      const int a = q.a[j], b = q.b[j];
      const double u = (2.0 * (q.pixel[j] % W) + 1.0) / W - 1.0, v = 1.0 - (2.0 * (q.pixel[j] / W) + 1.0) / H;
      const double ex = P.uv(b, 0) - P.uv(a, 0), ey = P.uv(b, 1) - P.uv(a, 1);
      const double qx = u - P.uv(a, 0), qy = v - P.uv(a, 1), l2 = ex * ex + ey * ey;
      const double t = l2 > 0 ? std::clamp((qx * ex + qy * ey) / l2, 0.0, 1.0) : 0.0;
      const double rx = qx - t * ex, ry = qy - t * ey;
      const double gx = -2.0 * g * q.w[j];
      g_uv(a, 0) += gx * (1 - t) * rx;
      g_uv(a, 1) += gx * (1 - t) * ry;
      g_uv(b, 0) += gx * t * rx;
      g_uv(b, 1) += gx * t * ry;
    }
  }
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (P.in_front[static_cast<size_t>(i)]) dL_dV.row(i) += g_uv.row(i) * P.jacobian[static_cast<size_t>(i)];
}

}  // namespace shape
