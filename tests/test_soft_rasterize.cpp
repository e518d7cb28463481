// Soft rasterizer: analytic gradients against finite differences, saturation, culling, agreement with the
// hard rasterizer, bad input.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>

#include <gtest/gtest.h>

#include "libshape/core/error.h"
#include "libshape/render/camera.h"
#include "libshape/render/neg_iou_loss.h"
#include "libshape/render/rasterize_faces.h"
#include "libshape/render/soft_rasterize.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

namespace {

using shape::SoftRasterPath;
using shape::SoftRasterSettings;

// Runs `check(path)` on the scalar reference and on the SIMD path with each instruction set this CPU runs
// (the best of which soft_rasterize uses by default), naming the one that fails.
template <class Check>
void on_every_path(Check&& check) {
  {
    SCOPED_TRACE("scalar reference");
    check(SoftRasterPath::Scalar);
  }
  for (const std::string& target : shape::soft_raster_simd_targets()) {
    SCOPED_TRACE("SIMD " + target);
    shape::restrict_soft_raster_simd_target(target);
    check(SoftRasterPath::Simd);
  }
  shape::restrict_soft_raster_simd_target("");
}

// A few random triangles in the box [−0.5, 0.5]³.
void random_mesh(std::mt19937& rng, int faces, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  V.resize(3 * faces, 3);
  F.resize(faces, 3);
  for (int i = 0; i < V.rows(); ++i) V.row(i) << u(rng), u(rng), u(rng);
  for (int f = 0; f < faces; ++f) F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
}

// The central-difference step for a path. The SIMD path's per-pair terms carry float rounding (≈ 1e-7 of
// x, docs/conversion.md "Speed, fourth round"), which a difference quotient amplifies by 1/h: at the scalar
// path's step (1e-6) that noise alone is ~1e-2 of the gradient. At 3e-4 the noise has shrunk 300-fold and
// the truncation error (h/ℓ)², ℓ ≈ 0.03 the σ's length scale in world units at these sizes, is still ~1e-4
// (measured worst over both tests: 3.5e-3 at 1e-5, 3.3e-4 at 1e-4, 1.5e-4 at 3e-4, 3.1e-3 at 1e-3).
double fd_step(SoftRasterPath path) { return path == SoftRasterPath::Scalar ? 1e-6 : 3e-4; }

// Compares the analytic gradient of `loss` (a function of the silhouette, returning L and dL/dA) with
// central differences over every vertex coordinate.
template <class Loss>
void check_gradient(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const shape::Camera& cam,
                    const SoftRasterSettings& s, Loss&& loss) {
  const auto fwd = shape::soft_rasterize(V, F, cam, s);
  std::vector<double> dA;
  loss(fwd.alpha, &dA);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(V.rows(), 3);
  shape::accumulate_soft_rasterize_backward(V, cam, fwd, dA, g);

  const Eigen::MatrixXd fd = shape::test::central_differences(
      V, [&](const Eigen::MatrixXd& X) { return loss(shape::soft_rasterize(X, F, cam, s).alpha, nullptr); },
      fd_step(s.path));
  ASSERT_GT(fd.norm(), 1e-8) << "the loss does not depend on the vertices: a meaningless check";
  EXPECT_LT((g - fd).norm() / fd.norm(), 1e-3) << "analytic\n" << g << "\nfinite differences\n" << fd;
  EXPECT_LT((g - fd).cwiseAbs().maxCoeff() / fd.cwiseAbs().maxCoeff(), 1e-3);
}

TEST(SoftRasterize, GradientOfWeightedPixelsMatchesFiniteDifferences) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    random_mesh(rng, 4, V, F);
    // σ soft enough that the pixels sample the sigmoid's slope (24², σ 3e-3); cull_eps tiny so the cut-off's
    // jump (of size cull_eps) stays far below the finite-difference resolution.
    const auto cam = shape::look_at_camera(2.732, 25.0 + 10 * trial, 40.0 * trial, 15.0);
    std::uniform_int_distribution<int> pix(0, 24 * 24 - 1);
    std::normal_distribution<double> w(0, 1);
    std::vector<std::pair<int, double>> picked;
    for (int i = 0; i < 60; ++i) picked.emplace_back(pix(rng), w(rng));
    on_every_path([&](SoftRasterPath path) {
      check_gradient(V, F, cam, {24, 24, 3e-3, 1e-15, path},
                     [&](const std::vector<double>& A, std::vector<double>* dA) {
                       if (dA) dA->assign(A.size(), 0.0);
                       double L = 0;
                       for (const auto& [i, wi] : picked) {
                         L += wi * A[i];
                         if (dA) (*dA)[i] += wi;
                       }
                       return L;
                     });
    });
  }
}

TEST(SoftRasterize, GradientOfNegIouMatchesFiniteDifferences) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 3; ++trial) {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    random_mesh(rng, 6, V, F);
    const auto cam = shape::look_at_camera(2.732, -20.0 + 30 * trial, 100.0 * trial, 15.0);
    std::bernoulli_distribution coin(0.4);
    std::vector<double> T(20 * 20);
    for (auto& t : T) t = coin(rng) ? 1.0 : 0.0;
    on_every_path([&](SoftRasterPath path) {
      check_gradient(V, F, cam, {20, 20, 5e-3, 1e-15, path},
                     [&](const std::vector<double>& A, std::vector<double>* dA) {
                       return shape::neg_iou_loss(A, T, dA);
                     });
    });
  }
}

// The deformation's real workload: the 2700-face template stretched to a car's proportions.
void stretched_template(Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  shape::make_spherified_cube(15, V, F);
  V.col(0) *= 0.4;
  V.col(1) *= 0.3;
}

// The SIMD path against the scalar reference on the stretched template seen from a generic view, every
// stage of the default schedule, plus an odd-sized image (rows that end inside a vector, a last pixel near
// a face) and a coarse σ.
TEST(SoftRasterize, SimdPathMatchesScalarReference) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  stretched_template(V, F);
  const auto cam = shape::look_at_camera(2.732, 30, 45, 15.0);
  const std::vector<SoftRasterSettings> cases = {
      {32, 32, 1e-4, 1e-4}, {64, 64, 2.5e-5, 1e-4}, {128, 128, 3e-6, 1e-4}, {256, 256, 1e-6, 1e-4},
      {37, 29, 4e-4, 1e-4}, {16, 16, 1e-2, 1e-6},   {64, 64, 1e-2, 1e-4}};
  for (SoftRasterSettings s : cases) {
    SCOPED_TRACE(std::to_string(s.width) + "×" + std::to_string(s.height) + " σ " + std::to_string(s.sigma));
    s.path = SoftRasterPath::Scalar;
    const auto ref = shape::soft_rasterize(V, F, cam, s);
    std::vector<double> T(ref.alpha.size());
    for (size_t i = 0; i < T.size(); ++i) T[i] = (i / 7) % 3 == 0;  // some target, as the loss sees
    std::vector<double> dA;
    shape::neg_iou_loss(ref.alpha, T, &dA);
    Eigen::MatrixXd g_ref = Eigen::MatrixXd::Zero(V.rows(), 3);
    shape::accumulate_soft_rasterize_backward(V, cam, ref, dA, g_ref);
    ASSERT_GT(ref.pairs.count, 1000u);
    ASSERT_GT(g_ref.norm(), 0.0);
    on_every_path([&](SoftRasterPath path) {
      s.path = path;
      const auto fast = shape::soft_rasterize(V, F, cam, s);
      double worst_alpha = 0, worst_log = 0;
      for (size_t i = 0; i < ref.alpha.size(); ++i) {
        worst_alpha = std::max(worst_alpha, std::abs(fast.alpha[i] - ref.alpha[i]));
        worst_log = std::max(worst_log, std::abs(fast.log_transmittance[i] - ref.log_transmittance[i]) /
                                            std::max(1.0, std::abs(ref.log_transmittance[i])));
      }
      // The SIMD path's per-pair work is in float: x to ≈ 1e-7·κ·(E·px/r + 2) (the bound in
      // docs/conversion.md, "Speed, fourth round"), which at these boxes (E ≤ 16 pixels) and stages is
      // below 1e-5 in A; measured worst over every target here 1.4e-6 in A, 6.3e-6 in log(1 − A) and
      // 1.7e-6 in the gradient.
      const bool exact = path == SoftRasterPath::Scalar;  // the reference against itself
      EXPECT_LE(worst_alpha, exact ? 0.0 : 1e-5);
      EXPECT_LE(worst_log, exact ? 0.0 : 5e-5);
      // A pair right at the cut-off may fall either way by rounding; it carries D ≈ cull_eps.
      EXPECT_NEAR(static_cast<double>(fast.pairs.count), static_cast<double>(ref.pairs.count), 2.0);
      Eigen::MatrixXd g = Eigen::MatrixXd::Zero(V.rows(), 3);
      shape::accumulate_soft_rasterize_backward(V, cam, fast, dA, g);
      EXPECT_LE((g - g_ref).norm() / g_ref.norm(), exact ? 0.0 : 2e-5);
    });
  }
}

// AVX2 and AVX-512 (the targets with FMA) lay the lanes' work out in the same 16-lane blocks, so they give
// the same silhouette, pairs, loss gradient and vertex gradient bit for bit (docs/conversion.md, "Speed,
// fourth round" and "Speed, fifth round"); a conversion then writes the same .obj with either.
TEST(SoftRasterize, FmaTargetsAgreeBitForBit) {
  std::vector<std::string> fma;
  for (const std::string& t : shape::soft_raster_simd_targets())
    if (t == "AVX2" || t == "AVX3") fma.push_back(t);
  if (fma.size() < 2) GTEST_SKIP() << "this CPU does not run both AVX2 and AVX-512";
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  stretched_template(V, F);
  const auto cam = shape::look_at_camera(2.732, 30, 45, 15.0);
  for (const SoftRasterSettings& s : std::vector<SoftRasterSettings>{
           {32, 32, 1e-4, 1e-4}, {256, 256, 1e-6, 1e-4}, {37, 29, 4e-4, 1e-4}, {64, 64, 1e-2, 1e-4}}) {
    SCOPED_TRACE(std::to_string(s.width) + "×" + std::to_string(s.height) + " σ " + std::to_string(s.sigma));
    std::vector<double> T(static_cast<size_t>(s.width) * s.height);
    for (size_t i = 0; i < T.size(); ++i) T[i] = (i / 7) % 3 == 0 ? 1.0 : 0.25 * (i % 5);
    std::vector<shape::SoftSilhouette> sil;
    std::vector<std::vector<double>> dA;
    std::vector<Eigen::MatrixXd> g;
    for (const std::string& target : fma) {
      shape::restrict_soft_raster_simd_target(target);
      sil.push_back(shape::soft_rasterize(V, F, cam, s));
      dA.emplace_back();
      shape::neg_iou_loss(sil.back().alpha, T, &dA.back(), 0.5);
      g.push_back(Eigen::MatrixXd::Zero(V.rows(), 3));
      shape::accumulate_soft_rasterize_backward(V, cam, sil.back(), dA.back(), g.back());
    }
    shape::restrict_soft_raster_simd_target("");
    ASSERT_GT(sil[0].pairs.count, 1000u);
    EXPECT_EQ(sil[0].alpha, sil[1].alpha);
    EXPECT_EQ(sil[0].log_transmittance, sil[1].log_transmittance);
    EXPECT_EQ(sil[0].pairs.count, sil[1].pairs.count);
    EXPECT_EQ(dA[0], dA[1]);
    EXPECT_TRUE((g[0].array() == g[1].array()).all())
        << "largest difference " << (g[0] - g[1]).cwiseAbs().maxCoeff();
  }
}

TEST(SoftRasterize, SaturatedPixelsStayFiniteWithZeroGradient) {
  // Fifty copies of a large triangle: inside, every D ≈ 1 and the product underflows.
  Eigen::MatrixXd V(3, 3);
  V << -0.6, -0.5, 0, 0.6, -0.5, 0, 0, 0.6, 0;
  Eigen::MatrixXi F(50, 3);
  for (int f = 0; f < 50; ++f) F.row(f) << 0, 1, 2;
  const auto cam = shape::look_at_camera(2.732, 0, 0, 15.0);
  SoftRasterSettings s{32, 32, 1e-4, 1e-4};
  const auto fwd = shape::soft_rasterize(V, F, cam, s);
  const int centre = 16 * 32 + 16;
  EXPECT_EQ(fwd.alpha[centre], 1.0);
  // Deep inside, each copy's D is clamped to 1 − cull_eps: 50 · log(1e-4) ≈ −460.
  EXPECT_NEAR(fwd.log_transmittance[centre], 50 * std::log(1e-4), 1e-6);
  std::vector<double> dA(fwd.alpha.size(), 1.0);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(3, 3);
  shape::accumulate_soft_rasterize_backward(V, cam, fwd, dA, g);
  EXPECT_TRUE(g.allFinite());
  EXPECT_GT(g.norm(), 0.0);  // the rim pixels still pull the edges
}

TEST(SoftRasterize, SharpSilhouetteMatchesHardRasterizer) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(15, V, F);
  V *= 0.5;
  V.col(2) *= 1.6;
  const int res = 64;
  for (const auto& cam : shape::sphere_cameras(6, 2.732, 15.0)) {
    const auto soft = shape::soft_rasterize(V, F, cam, {res, res, 1e-7, 1e-4});
    const auto hard = shape::rasterize_faces(shape::project_to_pixels(V, cam, res, res), F, res, res);
    int differ = 0, covered = 0;
    for (int i = 0; i < res * res; ++i) {
      covered += hard.face[i] >= 0;
      differ += (soft.alpha[i] > 0.5) != (hard.face[i] >= 0);
    }
    EXPECT_GT(covered, 300);
    EXPECT_LE(differ, 2) << "soft and hard silhouettes disagree on " << differ << " pixels";
  }
}

TEST(SoftRasterize, CullingChangesAlphaByLessThanItsBound) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(15, V, F);
  V *= 0.5;
  const auto cam = shape::look_at_camera(2.732, 30, 45, 15.0);
  const auto culled = shape::soft_rasterize(V, F, cam, {64, 64, 1e-4, 1e-4});
  const auto full = shape::soft_rasterize(V, F, cam, {64, 64, 1e-4, 1e-14});
  double worst = 0;
  for (size_t i = 0; i < full.alpha.size(); ++i)
    worst = std::max(worst, std::abs(full.alpha[i] - culled.alpha[i]));
  // Each culled face contributes D < 1e-4; a pixel is near at most a handful of faces.
  EXPECT_LT(worst, 1e-3);
}

TEST(SoftRasterize, RejectsBadInput) {
  Eigen::MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  Eigen::MatrixXi F(1, 3);
  F << 0, 1, 3;
  const auto cam = shape::look_at_camera(2.732, 0, 0);
  EXPECT_THROW(shape::soft_rasterize(V, F, cam, {}), shape::Error);
  F << 0, 1, 2;
  EXPECT_THROW(shape::soft_rasterize(V, F, cam, {0, 64, 1e-4, 1e-4}), shape::Error);
  EXPECT_THROW(shape::soft_rasterize(V, F, cam, {64, 64, 0.0, 1e-4}), shape::Error);
  EXPECT_THROW(shape::soft_rasterize(V, F, cam, {64, 64, 1e-4, 0.7}), shape::Error);
  const auto fwd = shape::soft_rasterize(V, F, cam, {});
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(3, 3);
  EXPECT_THROW(shape::accumulate_soft_rasterize_backward(V, cam, fwd, std::vector<double>(5), g),
               shape::Error);
  EXPECT_THROW(shape::neg_iou_loss({0.5}, {1.0, 0.0}), shape::Error);
}

}  // namespace

namespace {

// The hard rasterizer's obvious form: every pixel of each face's bounding box tested.
shape::FaceBuffer rasterize_whole_boxes(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int w, int h) {
  shape::FaceBuffer buf;
  buf.width = w, buf.height = h;
  buf.face.assign(static_cast<size_t>(w) * h, -1);
  buf.depth.assign(static_cast<size_t>(w) * h, std::numeric_limits<float>::infinity());
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const double x0 = P(F(f, 0), 0), y0 = P(F(f, 0), 1), z0 = P(F(f, 0), 2);
    const double x1 = P(F(f, 1), 0), y1 = P(F(f, 1), 1), z1 = P(F(f, 1), 2);
    const double x2 = P(F(f, 2), 0), y2 = P(F(f, 2), 1), z2 = P(F(f, 2), 2);
    if (z0 <= 1e-6 || z1 <= 1e-6 || z2 <= 1e-6) continue;
    const double area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if (area == 0 || !std::isfinite(area)) continue;
    const int xmin = std::max(0, static_cast<int>(std::floor(std::min({x0, x1, x2}) - 0.5)));
    const int xmax = std::min(w - 1, static_cast<int>(std::ceil(std::max({x0, x1, x2}) - 0.5)));
    const int ymin = std::max(0, static_cast<int>(std::floor(std::min({y0, y1, y2}) - 0.5)));
    const int ymax = std::min(h - 1, static_cast<int>(std::ceil(std::max({y0, y1, y2}) - 0.5)));
    for (int y = ymin; y <= ymax; ++y)
      for (int x = xmin; x <= xmax; ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((x1 - px) * (y2 - py) - (x2 - px) * (y1 - py)) * (1.0 / area);
        const double w1 = ((x2 - px) * (y0 - py) - (x0 - px) * (y2 - py)) * (1.0 / area);
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        const float d = static_cast<float>(1.0 / (w0 / z0 + w1 / z1 + w2 / z2));
        const size_t i = static_cast<size_t>(y) * w + x;
        if (d < buf.depth[i]) buf.depth[i] = d, buf.face[i] = static_cast<int>(f);
      }
  }
  return buf;
}

}  // namespace

// The per-row span of rasterize_faces covers exactly the pixels the whole-box test covers: random
// triangles of every size and shape, slivers with nearly horizontal or vertical edges, pixel-aligned
// vertices, faces reaching far outside the image, both windings, into a reused buffer of another size.
TEST(RasterizeFaces, RowSpansMatchTheWholeBoxReference) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-20.0, 84.0), z(0.5, 3.0), tiny(-1e-7, 1e-7);
  std::uniform_int_distribution<int> kind(0, 5), grid(0, 64);
  const int n = 3000;
  Eigen::MatrixXd P(3 * n, 3);
  Eigen::MatrixXi F(n, 3);
  for (int f = 0; f < n; ++f) {
    const int k = kind(rng);
    for (int c = 0; c < 3; ++c) {
      Eigen::RowVector3d p(u(rng), u(rng), z(rng));
      if (k == 1) p.head<2>() << grid(rng), grid(rng);       // on pixel corners
      if (k == 2 && c > 0) p.y() = P(3 * f, 1) + tiny(rng);  // a nearly horizontal sliver
      if (k == 3 && c > 0) p.x() = P(3 * f, 0) + tiny(rng);  // a nearly vertical one
      if (k == 4) p.head<2>() *= 1e5;                        // far outside the image
      if (k == 5 && c > 0)
        p.head<2>() = P.row(3 * f).head<2>() + 0.3 * (p.head<2>() - P.row(3 * f).head<2>()) / 20;
      P.row(3 * f + c) = p;
    }
    F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  shape::FaceBuffer buf;
  shape::rasterize_faces(P, F, 100, 30, 1e-6, buf);  // a different size first: the buffer is reused
  for (const auto& [w, h] : {std::pair{64, 64}, std::pair{61, 47}}) {
    shape::rasterize_faces(P, F, w, h, 1e-6, buf);
    const shape::FaceBuffer ref = rasterize_whole_boxes(P, F, w, h);
    ASSERT_EQ(buf.width, w);
    ASSERT_EQ(buf.height, h);
    EXPECT_EQ(buf.face, ref.face) << w << "×" << h;
    EXPECT_EQ(buf.depth, ref.depth) << w << "×" << h;
    EXPECT_GT(ref.covered_count(), static_cast<size_t>(w * h / 2));  // a check with something in it
    EXPECT_EQ(shape::rasterize_faces(P, F, w, h).face, ref.face);
    std::vector<double> mask(7, 0.5);  // overwritten, whatever its size and contents
    shape::rasterize_coverage(P, F, w, h, 1e-6, mask);
    std::vector<double> covered(ref.face.size());
    for (size_t i = 0; i < covered.size(); ++i) covered[i] = ref.face[i] >= 0 ? 1.0 : 0.0;
    EXPECT_EQ(mask, covered) << w << "×" << h;
  }
}

// The coverage is rasterize_faces' covered set also where that set is decided by the depth buffer: faces
// behind or at the near plane, a face whose weights overflow (a sub-normal area), a vertex at NaN.
TEST(RasterizeFaces, CoverageMatchesTheFaceBufferOnDegenerateFaces) {
  Eigen::MatrixXd P(12, 3);
  P << 2, 2, 1, 30, 3, 1, 10, 28, 1,           // an ordinary face
      5, 5, -1, 20, 5, 2, 5, 20, 2,            // a vertex behind the eye
      0, 0, 1, 1e-160, 0, 1, 0, 1e-160, 1,     // area 1e-320: 1/area overflows, the weights are NaN
      std::nan(""), 4, 1, 12, 4, 1, 4, 12, 1;  // a NaN vertex
  Eigen::MatrixXi F(5, 3);
  F << 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 2, 1, 0;
  for (const double near : {1e-6, 1.5}) {
    const shape::FaceBuffer buf = shape::rasterize_faces(P, F, 32, 32, near);
    std::vector<double> mask;
    shape::rasterize_coverage(P, F, 32, 32, near, mask);
    ASSERT_EQ(mask.size(), buf.face.size());
    for (size_t i = 0; i < mask.size(); ++i) EXPECT_EQ(mask[i], buf.face[i] >= 0 ? 1.0 : 0.0) << i;
    EXPECT_EQ(buf.covered_count() > 0, near < 1);
  }
  std::vector<double> mask;
  EXPECT_THROW(shape::rasterize_coverage(P, F, 0, 32, 1e-6, mask), shape::Error);
  F(1, 2) = 12;
  EXPECT_THROW(shape::rasterize_coverage(P, F, 32, 32, 1e-6, mask), shape::Error);
}
