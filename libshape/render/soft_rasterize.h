#pragma once
// Soft silhouette rasterizer after SoftRas (Liu et al., ICCV 2019) with its exact analytic backward pass.
//
// For pixel i and face j, D_ij = sigmoid(δ_ij · d²(i, j) / σ), with d the distance from the pixel centre to
// the face's edges in normalized image units ([−1, 1] across the image, render/camera.h) and δ = +1 inside
// the projected face (either winding), −1 outside; the silhouette is A_i = 1 − Π_j (1 − D_ij).
//
// The product is accumulated in log space, log(1 − A_i) = −Σ_j softplus(δ d²/σ), so faces that saturate
// (D ≈ 1 deep inside) neither underflow the forward pass nor make the backward pass divide by ~0:
// ∂A_i/∂x_ij = (1 − A_i) · D_ij with x_ij = δ d²/σ, no quotient. Where d² > σ·ln((1 − cull_eps)/cull_eps)
// the pair is cut: outside pixels that far from a face skip it (D < cull_eps taken as 0), inside pixels that
// deep take D = 1 − cull_eps with zero gradient (D > 1 − cull_eps clamped), without the nearest-edge search or a stored
// pair; so the cost follows the pixels near the projected edges rather than pixels × faces. The backward
// pass is the exact gradient of this clamped forward pass.
#include <vector>

#include <Eigen/Core>

#include "libshape/render/camera.h"

namespace shape {

struct SoftRasterSettings {
  int width = 64, height = 64;
  double sigma = 1e-4;
  double cull_eps = 1e-4;
};

// One (pixel, face) pair that was not culled, as the backward pass replays it: D = sigmoid(x), x = δ d²/σ,
// the nearest edge's endpoints a, b (vertex indices), the parameter t of the nearest point q = a + t(b − a)
// and p − q in normalized image units.
struct SoftPair {
  int pixel, a, b;
  double D, dx_dd2, t, rx, ry;  // dx_dd2 = δ/σ
};

struct SoftSilhouette {
  int width = 0, height = 0;
  std::vector<double> alpha;              // A_i, row-major, row 0 at the top (as rasterize_faces)
  std::vector<double> log_transmittance;  // log(1 − A_i)
  std::vector<SoftPair> pairs;            // for soft_rasterize_backward
};

// Renders the soft silhouette of the triangles F of world-space points V (n×3) seen by `camera`. Faces
// with a vertex at or behind the eye (camera depth ≤ 1e-9) are skipped.
// Throws shape::Error when the image size is < 1, σ ≤ 0, cull_eps is not in (0, 0.5), V is not n×3 or an
// index of F is out of range.
SoftSilhouette soft_rasterize(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                              const SoftRasterSettings& settings);
// The same into `out`, reusing its buffers (an optimization loop renders thousands of times).
void soft_rasterize(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Camera& camera,
                    const SoftRasterSettings& settings, SoftSilhouette& out);

// Backward pass of soft_rasterize: given dL/dA (one value per pixel) and the forward result for the same
// V, camera and settings, ADDS dL/dV (n×3, through the perspective projection) to `dL_dV`, which must
// be n×3. Throws shape::Error when the sizes disagree.
void soft_rasterize_backward(const Eigen::MatrixXd& V, const Camera& camera, const SoftSilhouette& forward,
                             const std::vector<double>& dL_dalpha, Eigen::MatrixXd& dL_dV);

}  // namespace shape
