#pragma once
// Internal to the render module: the per-face data both paths of soft_rasterize's forward pass share, and
// the SIMD kernels (soft_rasterize_simd.cpp, compiled by Google Highway for several x86 instruction sets,
// one of which is chosen at run time). Not part of the library's interface.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "libshape/render/soft_rasterize.h"

namespace shape::detail {

// A face projected into normalized image coordinates. Edge k runs from p_k to p_{k+1}: e_k = p_{k+1} − p_k.
// Signed distance of (u, v) to edge line k, positive inside (either winding):
// s_k = (e_k × ((u, v) − p_k)) · nscale_k, nscale_k = sign(area)/|e_k| (0 for a degenerate face, which has
// no inside). [x0, x1] × [y0, y1]: the pixel box of the face's bounding box widened by the cut-off radius.
struct RasterFace {
  int idx[3];
  double px[3], py[3], ex[3], ey[3], inv_len2[3], nscale[3];
  bool degenerate;
  int x0, x1, y0, y1;
};

// The faces to render: vertex indices a[j], b[j], c[j] (j < count) and the vertices' normalized image
// coordinates u, v; a vertex at or behind the eye has in_front 0 and NaN coordinates.
struct FaceList {
  const int32_t *a, *b, *c;
  size_t count;
  const double *u, *v;
  const char* in_front;
};

struct RasterConstants {
  int width, height;
  double r;          // cut-off radius, sqrt(cull_d2)
  double cull_d2;    // σ ln((1 − ε)/ε)
  double inv_sigma;  // 1/σ
  double log_eps;    // log ε, a deep-inside face's log(1 − D)
};

// Fills `f` for face j of `faces`; false when a vertex is behind the eye or the widened box misses the image.
bool setup_face(const FaceList& faces, size_t j, const RasterConstants& c, RasterFace& f);

// Adds every face's terms to the per-pixel sums (width·height each), log_t += log(1 − D) = −softplus(x)
// (log ε for deep pixels), and appends the kept pairs to `pairs` (growing its arrays as needed, `count`
// updated). Float lanes: x, D and w carry float rounding (the bound: docs/conversion.md, "Speed, fourth
// round"); the sums are double.
void soft_forward_simd(const FaceList& faces, const RasterConstants& c, double* log_t, SoftPairs& pairs);

// alpha = −expm1(log_t), 0 where log_t = 0 (n pixels).
void soft_finalize_simd(size_t n, const double* log_t, double* alpha);

// Adds, for every pair, ∂L/∂(u, v) of its segment's endpoints to g_uv (u, v of vertex i at 2i, 2i + 1),
// with ∂L/∂d² = dL/dA · (1 − A) · w (accumulate_soft_rasterize_backward's formula, in double). u_of, v_of:
// the vertices' normalized image coordinates; dL_dalpha, alpha: one value per pixel.
void soft_backward_simd(const SoftPairs& pairs, int width, int height, const double* u_of, const double* v_of,
                        const double* dL_dalpha, const double* alpha, double* g_uv);

// Σ A·T and Σ (A + T − A·T) over n pixels.
void iou_sums_simd(size_t n, const double* alpha, const double* target, double& inter, double& uni);

// out_i = −(T_i·U − I·(1 − T_i))·s over n pixels (neg_iou_loss's gradient, I and U its sums).
void iou_gradient_simd(size_t n, const double* target, double inter, double uni, double s, double* out);

// Makes sure pairs' arrays hold at least `size` entries.
void reserve_pairs(SoftPairs& pairs, size_t size);

}  // namespace shape::detail
