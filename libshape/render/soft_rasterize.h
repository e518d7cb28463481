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
//
// The SIMD path (the default) sets up the faces a vector at a time and evaluates the pairs in float lanes,
// lengths in units of the cut-off radius, each lane's values affine in its pixel offset from an origin taken
// in double: faces with small boxes one face per lane (sorted by box area), larger ones a run of pixels per
// vector. The nearest-edge distance is the minimum over the three segments, the same distance as the
// reference's case split. Its error against the reference is float rounding (bound and measured figures:
// docs/conversion.md, "Speed, fourth round"). The instruction set is chosen at run time, so one binary runs
// on any x86-64.
#include <string>
#include <vector>

#include <Eigen/Core>

#include "libshape/render/camera.h"

namespace shape {

// Which implementation runs. Both give the same silhouette and pairs up to float rounding
// (tests/test_soft_rasterize.cpp: |ΔA| ≤ 1e-5, gradients within 2e-5 relative) and the same backward formula.
enum class SoftRasterPath {
  Simd,    // float lanes, many pairs at a time (Google Highway, the best instruction set this CPU has)
  Scalar,  // one pixel at a time in double, forward and backward: the slow, obviously correct reference
};

struct SoftRasterSettings {
  int width = 64, height = 64;
  double sigma = 1e-4;
  double cull_eps = 1e-4;
  SoftRasterPath path = SoftRasterPath::Simd;
};

// The (pixel, face) pairs that were not culled, as the backward pass replays them, structure of arrays:
// `count` entries (the arrays may be longer; the rest is scratch). For pair q: the pixel, the nearest edge's
// endpoints a, b (vertex indices) and w = D·δ/σ (D = sigmoid(x), x = δ d²/σ, so ∂A/∂d² = (1 − A)·w). The
// backward pass recomputes the nearest point on segment ab from the projected vertices.
struct SoftPairs {
  size_t count = 0;
  std::vector<int> pixel, a, b;
  std::vector<double> w;
};

struct SoftSilhouette {
  Eigen::Index vertices = 0;  // rows of the V it was rendered from
  int width = 0, height = 0;
  std::vector<double> alpha;                   // A_i, row-major, row 0 at the top (as rasterize_faces)
  std::vector<double> log_transmittance;       // log(1 − A_i)
  SoftPairs pairs;                             // for accumulate_soft_rasterize_backward
  SoftRasterPath path = SoftRasterPath::Simd;  // the forward pass that made it; the backward takes the same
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
// be n×3. Throws shape::Error when the sizes disagree (V's rows and the forward pass's, dL/dA and the pixels,
// dL/dV and V).
void accumulate_soft_rasterize_backward(const Eigen::MatrixXd& V, const Camera& camera,
                                        const SoftSilhouette& forward, const std::vector<double>& dL_dalpha,
                                        Eigen::MatrixXd& dL_dV);

// The instruction sets the SIMD path was compiled for that this CPU runs, best first (Highway's names:
// "AVX3", "AVX2", "SSE4", ...); SoftRasterPath::Simd uses the first unless restricted.
std::vector<std::string> soft_raster_simd_targets();
// Restricts the SIMD path to the instruction set `name` (one of soft_raster_simd_targets()), or lifts the
// restriction when `name` is empty. Process-wide and not thread-safe: for tests and benchmarks, called
// while no soft_rasterize runs. Throws shape::Error when `name` is not in soft_raster_simd_targets().
void restrict_soft_raster_simd_target(const std::string& name);

}  // namespace shape
