// Symmetric conversion (issue 12): mirror cameras, the tied vertex parametrization, the half-view objective
// against the full-view one, and the conversion's output being exactly mirror-symmetric.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/LU>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/deform/camera_angles.h"
#include "libshape/deform/deform_objective.h"
#include "libshape/deform/deform_to_template.h"
#include "libshape/deform/surface_attraction.h"
#include "libshape/deform/vertex_parametrization.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/render/camera.h"
#include "libshape/render/mirror_cameras.h"
#include "libshape/render/soft_rasterize.h"
#include "libshape/template/load_template.h"
#include "libshape/template/mirror_map.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

namespace {

// A car-like box with a block on one side only (so the CAD itself is not mirror-symmetric), as a soup.
void lopsided_box(Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  V.resize(0, 3);
  F.resize(0, 3);
  const auto add_box = [&](const Eigen::Vector3d& c, const Eigen::Vector3d& h) {
    const Eigen::Index v0 = V.rows(), f0 = F.rows();
    V.conservativeResize(v0 + 8, 3);
    for (int i = 0; i < 8; ++i)
      V.row(v0 + i) << c.x() + (i & 1 ? h.x() : -h.x()), c.y() + (i & 2 ? h.y() : -h.y()),
          c.z() + (i & 4 ? h.z() : -h.z());
    Eigen::MatrixXi B(12, 3);
    B << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3,
        7, 5;
    F.conservativeResize(f0 + 12, 3);
    F.bottomRows(12) = B.array() + static_cast<int>(v0);
  };
  add_box({0, 0, 0}, {0.9, 0.6, 2.0});
  add_box({0.7, -0.5, 0.8}, {0.35, 0.3, 0.4});
}

// Mirror image of a per-vertex field about x = 0 through the map: (Mg)_i = mirror(g_m(i)).
Eigen::MatrixXd mirrored(const Eigen::MatrixXd& G, const Eigen::VectorXi& m) {
  Eigen::MatrixXd out(G.rows(), 3);
  for (Eigen::Index i = 0; i < G.rows(); ++i) out.row(i) << -G(m(i), 0), G(m(i), 1), G(m(i), 2);
  return out;
}

// A symmetric shape on the template (T: unit sphere points): stretched to car proportions inside the unit
// box, then moved by a random symmetric displacement through the tied parametrization.
Eigen::MatrixXd symmetric_shape(const Eigen::MatrixXd& T, const Eigen::VectorXi& m, unsigned seed) {
  Eigen::MatrixXd V0 = T;
  V0.col(0) *= 0.2;
  V0.col(1) *= 0.15;
  V0.col(2) *= 0.45;
  shape::VertexParametrization par(V0, m);
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 0.3);
  Eigen::MatrixXd d(par.unknowns(), 3), c(1, 3);
  for (Eigen::Index i = 0; i < d.size(); ++i) d.data()[i] = g(rng);
  c << 0.3, 0.05, -0.02;  // c_x is ignored in symmetric mode
  Eigen::MatrixXd V;
  par.forward(d, c, V);
  return V;
}

void expect_exact_mirror(const Eigen::MatrixXd& V, const Eigen::VectorXi& m) {
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    ASSERT_EQ(V(m(i), 0), -V(i, 0)) << "vertex " << i;
    ASSERT_EQ(V(m(i), 1), V(i, 1)) << "vertex " << i;
    ASSERT_EQ(V(m(i), 2), V(i, 2)) << "vertex " << i;
  }
}

}  // namespace

TEST(MirrorCameras, MirroredCameraSeesTheMirroredSceneFlipped) {
  const shape::Camera c = shape::look_at_camera(2.7, 23.0, 41.0, 15.0);
  const shape::Camera m = shape::mirror_camera(c);
  // The same camera as looking at the origin from the mirrored eye (SoftRas's azimuth −a).
  const shape::Camera l = shape::look_at_camera(2.7, 23.0, -41.0, 15.0);
  EXPECT_LT((m.R - l.R).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((m.eye - l.eye).norm(), 1e-15);
  EXPECT_NEAR(m.R.determinant(), c.R.determinant(), 1e-12);  // the same look-at frame, not a reflection
  Eigen::MatrixXd P(2, 3);
  P << 0.1, -0.2, 0.3, -0.4, 0.25, 0.05;
  Eigen::MatrixXd Q = P;
  Q.col(0) *= -1;
  const int W = 64;
  const Eigen::MatrixXd a = shape::project_to_pixels(P, c, W, W), b = shape::project_to_pixels(Q, m, W, W);
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(b(i, 0), W - a(i, 0), 1e-12);
    EXPECT_EQ(b(i, 1), a(i, 1));
    EXPECT_EQ(b(i, 2), a(i, 2));
  }
}

TEST(MirrorCameras, PairedSetsArePairedAndTheFibonacciSetIsNot) {
  for (int n : {32, 33, 2, 1}) {
    const auto cams = shape::mirror_paired_sphere_cameras(n, 2.732, 15.0);
    ASSERT_EQ(static_cast<int>(cams.size()), n);
    const std::vector<int> p = shape::mirror_camera_partners(cams);
    for (int v = 0; v + 1 < n; v += 2) EXPECT_EQ(p[v], v + 1) << n;
    if (n % 2 == 1) EXPECT_EQ(p[n - 1], n - 1) << n;
    for (const auto& c : cams) EXPECT_NEAR(c.eye.norm(), 2.732, 1e-12);
    // The lattice spreads them: no two within 5° (the closest are a pair near the plane).
    double closest = 1;
    for (int v = 0; v < n; ++v)
      for (int w = v + 1; w < n; ++w) closest = std::min(closest, (cams[v].eye - cams[w].eye).norm() / 2.732);
    if (n >= 32) EXPECT_GT(closest, 2 * std::sin(2.5 * M_PI / 180)) << n;  // measured 6.1° at 32
  }
  // The Fibonacci lattice the non-symmetric conversion uses has no mirror pairs: symmetric conversion
  // brings its own set.
  const std::vector<int> fib = shape::mirror_camera_partners(shape::sphere_cameras(32, 2.732, 15.0));
  EXPECT_EQ(std::count(fib.begin(), fib.end(), -1), 32);
}

TEST(MirrorCameras, SoftRasCamerasAreMirrorPaired) {
  const auto path = shape::test::shared_dir() / "reference" / "softras" / "camera.npy";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found (set SHAPEKIT_SHARED_DIR)";
  const auto cams = shape::cameras_from_angles(shape::read_camera_angles(path), 15.0);
  const std::vector<int> p = shape::mirror_camera_partners(cams);
  int paired = 0, self = 0, none = 0;
  for (int v = 0; v < static_cast<int>(p.size()); ++v)
    paired += p[v] >= 0 && p[v] != v, self += p[v] == v, none += p[v] < 0;
  // Measured: azimuths every 15° from 0° at each elevation, so a ↔ −a pairs all but azimuths 0° and 180°.
  std::cout << "SoftRas camera.npy: " << paired / 2 << " mirror pairs, " << self << " on the plane, " << none
            << " unpaired\n";
  EXPECT_EQ(none, 0);
  EXPECT_EQ(paired + self, 120);
}

TEST(VertexParametrization, SymmetricModeIsExactAndItsChainRuleMatchesFiniteDifferences) {
  for (int grid : {15, 4}) {  // the default template (no vertex on the plane) and one with a column on it
    Eigen::MatrixXd T;
    Eigen::MatrixXi TF;
    shape::make_spherified_cube(grid, T, TF);
    const shape::MirrorMap mm = shape::mirror_map(T, TF);
    ASSERT_TRUE(mm.symmetric()) << mm.reason;
    const Eigen::VectorXi& m = mm.vertex;
    // An initial shape that is not quite symmetric: the parametrization symmetrizes it.
    Eigen::MatrixXd V0 = T * 0.4;
    V0(3, 0) += 0.01;
    shape::VertexParametrization par(V0, m);
    EXPECT_TRUE(par.symmetric());
    const int classes = (mm.on_plane + static_cast<int>(T.rows())) / 2;
    EXPECT_EQ(par.unknowns(), classes);
    expect_exact_mirror(par.initial(), m);
    std::mt19937 rng(grid);
    std::normal_distribution<double> g(0.0, 0.5);
    Eigen::MatrixXd d(par.unknowns(), 3), c(1, 3), W(T.rows(), 3), V, gV, gd, gc;
    for (Eigen::Index i = 0; i < d.size(); ++i) d.data()[i] = g(rng);
    for (Eigen::Index i = 0; i < W.size(); ++i) W.data()[i] = g(rng);
    c << 0.7, -0.3, 0.2;
    par.forward(d, c, V);
    expect_exact_mirror(V, m);
    for (Eigen::Index i = 0; i < T.rows(); ++i)
      if (m(i) == i) EXPECT_EQ(V(i, 0), 0.0);
    // E = Σ W∘V² (not symmetric itself): the tied unknowns' gradient against central differences.
    const auto energy = [&](const Eigen::MatrixXd& dd, const Eigen::MatrixXd& cc) {
      Eigen::MatrixXd X;
      par.forward(dd, cc, X);
      return (W.array() * X.array().square()).sum();
    };
    energy(d, c);
    gV = 2 * W.cwiseProduct(V);
    par.backward(gV, gd, gc);
    ASSERT_EQ(gd.rows(), par.unknowns());
    const Eigen::MatrixXd fd_d =
        shape::test::central_differences(d, [&](const Eigen::MatrixXd& x) { return energy(x, c); });
    const Eigen::MatrixXd fd_c =
        shape::test::central_differences(c, [&](const Eigen::MatrixXd& x) { return energy(d, x); });
    EXPECT_LT((gd - fd_d).norm() / fd_d.norm(), 1e-7) << grid;
    EXPECT_LT((gc - fd_c).norm() / fd_c.norm(), 1e-7) << grid;
    EXPECT_EQ(gc(0, 0), 0.0);  // c_x is pinned
    EXPECT_THROW(par.forward(Eigen::MatrixXd::Zero(T.rows(), 3), c, V), shape::Error);
  }
  Eigen::VectorXi bad(3);
  bad << 1, 2, 0;  // not an involution
  EXPECT_THROW(shape::VertexParametrization(Eigen::MatrixXd::Constant(3, 3, 0.1), bad), shape::Error);
  EXPECT_THROW(shape::VertexParametrization(Eigen::MatrixXd::Constant(4, 3, 0.1), bad), shape::Error);
}

// The half-view objective (one camera of each mirror pair, scored against its own target and its partner's
// flipped) against the full-view one on a symmetric mesh: same loss, same symmetrized gradient. Exact (to
// rounding) where the faces mirror onto faces (grid 4); on the default template the 120 faces of the quads
// the plane cuts mirror onto the other diagonal's split, so the soft silhouettes differ a little there.
TEST(DeformObjective, HalfTheViewsGiveTheFullLossAndGradientOnASymmetricMesh) {
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  lopsided_box(B, BF);
  B *= 0.2;
  for (int grid : {4, 15}) {
    Eigen::MatrixXd T;
    Eigen::MatrixXi TF;
    shape::make_spherified_cube(grid, T, TF);
    const shape::MirrorMap mm = shape::mirror_map(T, TF);
    ASSERT_TRUE(mm.symmetric());
    if (grid == 4) ASSERT_EQ(mm.unmatched_faces, 0);
    if (grid == 15) ASSERT_EQ(mm.unmatched_faces, 120);
    const Eigen::MatrixXd V = symmetric_shape(T, mm.vertex, 7);
    const auto cams = shape::mirror_paired_sphere_cameras(8, 2.732, 15.0);
    const shape::DeformObjectiveWeights w{0.03, 0.0003, 0.5, 0.002};
    shape::DeformObjective full(B, BF, T, TF, cams, w, {});
    shape::DeformObjective half(B, BF, T, TF, cams, w, {});
    half.set_mirror_partners(shape::mirror_camera_partners(cams));
    EXPECT_EQ(half.stands_for(0), 2);
    EXPECT_EQ(full.stands_for(0), 1);
    for (const auto& [res, sigma] : {std::pair{32, 1e-4}, std::pair{128, 3e-6}}) {
      full.set_stage(res, sigma, 1e-4);
      half.set_stage(res, sigma, 1e-4);
      Eigen::MatrixXd gf, gh;
      const shape::DeformLoss lf = full.evaluate(V, {0, 1, 2, 3, 4, 5, 6, 7}, gf);
      const shape::DeformLoss lh = half.evaluate(V, {0, 2, 4, 6}, gh);
      ASSERT_GT(lf.iou, 0.02);  // the shape does not fit the CAD: the silhouette term is not flat
      // Symmetrized gradients ((G + mirror G)/2, what the tied unknowns see) agree; the raw ones do not.
      const Eigen::MatrixXd sf = 0.5 * (gf + mirrored(gf, mm.vertex)),
                            sh = 0.5 * (gh + mirrored(gh, mm.vertex));
      const double dl = std::abs(lh.iou - lf.iou) / lf.iou, dg = (sh - sf).norm() / sf.norm();
      std::cout << "grid " << grid << ", " << res << "²: IoU loss " << lf.iou << " full, " << lh.iou
                << " half (relative difference " << dl << "), symmetrized gradient relative difference " << dg
                << ", raw " << (gh - gf).norm() / gf.norm() << "\n";
      EXPECT_GT((gh - gf).norm() / gf.norm(), 0.03);
      EXPECT_EQ(lh.laplacian, lf.laplacian);
      EXPECT_EQ(lh.surface, lf.surface);
      if (grid == 4) {
        // Exact in exact arithmetic; the float SIMD rasterizer's rounding (≈ 1e-6 of a pair's x,
        // docs/conversion.md "Speed, fourth round") differs between a view and its mirror image (measured
        // up to 3.8e-9 and 4.6e-7; the double-precision rasterizer's were below 1e-9 and 1e-7).
        EXPECT_LT(dl, 1e-7) << res;
        EXPECT_LT(dg, 1e-5) << res;
      } else {
        EXPECT_LT(dl, 1e-3) << res;
        EXPECT_LT(dg, 2e-2) << res;
      }
    }
  }
}

// Finite differences of the whole symmetric step: half-view objective through the tied parametrization.
TEST(DeformObjective, SymmetrizedGradientMatchesFiniteDifferences) {
  Eigen::MatrixXd B, T;
  Eigen::MatrixXi BF, TF;
  lopsided_box(B, BF);
  B *= 0.2;
  shape::make_spherified_cube(2, T, TF);
  const shape::MirrorMap mm = shape::mirror_map(T, TF);
  ASSERT_TRUE(mm.symmetric());
  const auto cams = shape::mirror_paired_sphere_cameras(5, 2.732, 15.0);  // 2 pairs and one on the plane
  const shape::DeformObjectiveWeights w{0.05, 0.01, 0.5, 0.01};
  shape::DeformObjective obj(B, BF, T, TF, cams, w, {});
  obj.set_mirror_partners(shape::mirror_camera_partners(cams));
  // The double-precision reference rasterizer: the float SIMD path's rounding would swamp differences at
  // this step (its own gradient is checked on every path in tests/test_soft_rasterize.cpp).
  obj.set_stage(32, 2e-3, 1e-4, shape::SoftRasterPath::Scalar);
  Eigen::MatrixXd V0 = T * 0.4;
  V0.col(2) *= 1.5;
  shape::VertexParametrization par(V0, mm.vertex);
  Eigen::MatrixXd d = Eigen::MatrixXd::Constant(par.unknowns(), 3, 0.1), c(1, 3), V, gV, gd, gc;
  c << 0, 0.1, -0.1;
  const std::vector<int> views = {0, 4, 2};
  const auto energy = [&](const Eigen::MatrixXd& dd, const Eigen::MatrixXd& cc) {
    Eigen::MatrixXd X, g;
    par.forward(dd, cc, X);
    return obj.evaluate(X, views, g).total;
  };
  par.forward(d, c, V);
  const shape::DeformLoss L = obj.evaluate(V, views, gV);
  EXPECT_GT(L.iou, 0.01);
  par.backward(gV, gd, gc);
  const Eigen::MatrixXd fd_d =
      shape::test::central_differences(d, [&](const Eigen::MatrixXd& x) { return energy(x, c); });
  const Eigen::MatrixXd fd_c =
      shape::test::central_differences(c, [&](const Eigen::MatrixXd& x) { return energy(d, x); });
  EXPECT_LT((gd - fd_d).norm() / fd_d.norm(), 1e-3);
  EXPECT_LT((gc - fd_c).norm() / fd_c.norm(), 1e-3);
  // Partner lists that do not fit are refused.
  EXPECT_THROW(obj.set_mirror_partners({1, 0}), shape::Error);
  EXPECT_THROW(obj.set_mirror_partners({1, 2, 0, 3, 4}), shape::Error);
}

TEST(DeformToTemplate, SymmetricConversionIsExactlyMirrorSymmetric) {
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  lopsided_box(B, BF);
  B.rowwise() += Eigen::RowVector3d(3.0, -1.0, 7.0);  // the plane is the body's x = 3, not x = 0
  shape::DeformOptions o;
  o.views = 16;
  o.views_per_iteration = 8;
  o.stages = {{32, 1e-4, 40}, {64, 2.5e-5, 30}};
  o.thin_stages.clear();  // a short test schedule: no 256²/512² thin stages
  o.surface_views = 24;
  o.surface_resolution = 128;
  o.symmetry_min_cad_mirror_iou = 0;  // the symmetric run itself, however lopsided the CAD
  for (int grid : {15, 4}) {
    Eigen::MatrixXd T;
    Eigen::MatrixXi TF;
    shape::make_spherified_cube(grid, T, TF);
    const shape::MirrorMap mm = shape::mirror_map(T, TF);
    const auto r = shape::deform_to_template(B, BF, T, TF, o);
    EXPECT_GT(r.train_iou, 0.85) << grid;
    // The body's own plane (mesh/sagittal_plane.h), not the box's centre, which the block moves by 7.5 cm.
    ASSERT_TRUE(r.mirror_plane.has_value());
    EXPECT_NEAR(r.center.x(), 3.0, 2e-3) << grid;
    EXPECT_EQ(r.center.x(), r.mirror_plane->offset);
    EXPECT_NEAR(r.mirror_plane->box_center, 3.075, 1e-12);
    const double plane = r.center.x(), tol = 1e-12 * (B.colwise().maxCoeff() - B.colwise().minCoeff()).norm();
    double worst = 0;
    for (Eigen::Index i = 0; i < r.V.rows(); ++i) {
      const Eigen::Index j = mm.vertex(i);
      worst = std::max(worst, std::abs((r.V(j, 0) - plane) + (r.V(i, 0) - plane)));
      ASSERT_EQ(r.V(j, 1), r.V(i, 1));
      ASSERT_EQ(r.V(j, 2), r.V(i, 2));
    }
    EXPECT_LE(worst, tol) << grid;  // exact in the normalized frame; the way back to metres rounds
    EXPECT_LT(shape::mirror_asymmetry(r.V, mm.vertex, plane), tol);
    // The CAD's block on one side shows in its mirror agreement.
    EXPECT_GT(r.cad_mirror_iou, 0.5);
    EXPECT_LT(r.cad_mirror_iou, 0.98);
    // Without symmetry the same options give a lopsided result.
    auto off = o;
    off.symmetry = false;
    const auto a = shape::deform_to_template(B, BF, T, TF, off);
    EXPECT_GT(shape::mirror_asymmetry(a.V, mm.vertex, plane), 1e-3) << grid;
    EXPECT_EQ(a.cad_mirror_iou, -1);
    EXPECT_FALSE(a.mirror_plane.has_value());
  }
  // A template without a mirror map: symmetric conversion refuses it and says how to go on.
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::make_spherified_cube(4, T, TF);
  T(5, 1) += 0.05;
  try {
    shape::deform_to_template(B, BF, T, TF, o);
    ADD_FAILURE() << "no error";
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--no-symmetry"), std::string::npos) << e.what();
  }
  o.symmetry = false;
  o.stages = {{32, 1e-4, 2}};
  o.thin_stages.clear();  // a short test schedule: no 256²/512² thin stages
  EXPECT_NO_THROW(shape::deform_to_template(B, BF, T, TF, o));
}

// A CAD whose mirror agreement comes out below DeformOptions::symmetry_min_cad_mirror_iou is converted again
// without symmetry from half the views, and the result is exactly that run's; at a floor of 0 the symmetric
// run is kept.
TEST(DeformToTemplate, AnAsymmetricCadIsConvertedAgainWithoutSymmetry) {
  Eigen::MatrixXd B, T;
  Eigen::MatrixXi BF, TF;
  lopsided_box(B, BF);
  shape::make_spherified_cube(4, T, TF);
  shape::DeformOptions o;
  o.views = 16;
  o.views_per_iteration = 8;
  o.stages = {{32, 1e-4, 30}, {64, 2.5e-5, 20}};
  o.thin_stages.clear();
  o.surface_views = 24;
  o.surface_resolution = 128;
  o.symmetry_min_cad_mirror_iou = 0;
  const shape::DeformResult sym = shape::deform_to_template(B, BF, T, TF, o);
  EXPECT_FALSE(sym.symmetry_dropped);
  ASSERT_TRUE(sym.mirror_plane.has_value());
  ASSERT_GT(sym.cad_mirror_iou, 0.5);
  ASSERT_LT(sym.cad_mirror_iou, 0.98);  // the block on one side (as in the test above)
  o.symmetry_min_cad_mirror_iou = 0.99;
  const shape::DeformResult r = shape::deform_to_template(B, BF, T, TF, o);
  EXPECT_TRUE(r.symmetry_dropped);
  EXPECT_FALSE(r.mirror_plane.has_value());
  EXPECT_EQ(r.cad_mirror_iou, sym.cad_mirror_iou);  // the symmetric run's figure, which decided it
  auto off = o;
  off.symmetry = false;
  off.views = 8;
  const shape::DeformResult a = shape::deform_to_template(B, BF, T, TF, off);
  EXPECT_FALSE(a.symmetry_dropped);
  EXPECT_EQ(r.V, a.V);  // deterministic: exactly the run without symmetry
  EXPECT_EQ(r.train_iou, a.train_iou);
  // At the CAD's own figure the symmetric run is kept: the run is repeated only strictly below it.
  o.symmetry_min_cad_mirror_iou = sym.cad_mirror_iou;
  EXPECT_FALSE(shape::deform_to_template(B, BF, T, TF, o).symmetry_dropped);
  o.symmetry_min_cad_mirror_iou = 1.5;
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, o), shape::Error);
}

// `--no-symmetry` gives what the converter gave before symmetric conversion existed: the vertex sum of a
// short conversion of the lopsided box as shapekit 6809297 (main before this change) wrote it (with the
// orientation barrier and repair, the thin-part weights and the completeness term, which came later, turned
// off: the short stages end below repeat_below_iou, so the thin-part weights would apply), and the option
// recorded in the sidecar
// either way. The sum is that of the float SIMD rasterizer (issue 17, fourth round), bit-identical on AVX2
// and AVX-512 (CPUs without FMA round differently), with the nearest points of mesh/closest_point_tree.h's
// own hierarchy (0.6.0; CGAL's AABB tree, which rounds differently, gave (22.921109583095948,
// −5.3107760026785353, −116.61439850074731)); with 6809297's double-precision rasterizer it was
// (36.095401354613266, −1.7560646734522156, −122.84543821404554), the same run's train IoU 0.8556 against
// 0.8573 with the float one: rounding moves the vertices along the surface, where the silhouettes do not
// hold them, not the fit.
TEST(DeformCli, NoSymmetryGivesTheOldResultAndTheSettingIsRecorded) {
  shape::test::TempDir dir("symmetry");
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  lopsided_box(B, BF);
  shape::write_obj(dir / "box.obj", B, BF);
  const std::string common = "deform --cad '" + (dir / "box.obj").string() +
                             "' --schedule 32:1e-4:30,64:2.5e-5:20 --views 16 --views-per-iter 6 --threads 1";
  const auto old = shape::test::run_cli(
      common +
      " --no-symmetry --orientation-weight 0 --orientation-repair-rounds 0 --thin-laplacian-weight 0.03"
      " --thin-flatten-weight 0.0003 --completeness-weight 0 --out '" +
      (dir / "off").string() + "'");
  ASSERT_EQ(old.status, 0) << old.output;
  const auto sym = shape::test::run_cli(common + " --out '" + (dir / "on").string() + "'");
  ASSERT_EQ(sym.status, 0) << sym.output;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::read_mesh(dir / "off" / "box.obj", V, F);
  std::cout.precision(17);
  std::cout << "--no-symmetry vertex sum: " << V.colwise().sum() << "\n";
  const Eigen::RowVector3d expected(22.343592845697092, -4.826785697089524, -114.77173010862523);
  const std::string simd =
      shape::soft_raster_simd_targets().empty() ? "" : shape::soft_raster_simd_targets()[0];
  if (simd == "AVX2" || simd == "AVX3")
    EXPECT_LT((V.colwise().sum() - expected).norm(), 1e-6 * V.cwiseAbs().sum());
  else
    std::cout << "golden vertex sum not compared: it was recorded with FMA lanes (AVX2, AVX3), this CPU's "
                 "best SIMD target is '"
              << simd << "'\n";
  const auto read_json = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  };
  EXPECT_EQ(read_json(dir / "off" / "box.json")["parameters"]["symmetry"], false);
  EXPECT_EQ(read_json(dir / "on" / "box.json")["parameters"]["symmetry"], true);
  EXPECT_EQ(read_json(dir / "on" / "box.json")["parameters"]["symmetry_min_cad_mirror_iou"], 0.95);
  // Above the box's mirror agreement (below 0.98, DeformToTemplate tests): converted again, said and recorded.
  const auto again = shape::test::run_cli(common + " --symmetry-min-mirror-iou 0.99 --out '" +
                                          (dir / "again").string() + "'");
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_NE(again.output.find("symmetry dropped: the CAD's mirror agreement"), std::string::npos)
      << again.output;
  const nlohmann::json rec = read_json(dir / "again" / "box.json");
  EXPECT_EQ(rec["symmetry_dropped"], true);
  EXPECT_EQ(rec["parameters"]["symmetry_min_cad_mirror_iou"], 0.99);
  EXPECT_TRUE(rec["quality"]["mirror_plane"].is_null());
  // Without --views: 64 views in mirror pairs, or the 32 of the non-symmetric default.
  for (const std::string& mode : {"", " --no-symmetry"}) {
    const auto out = dir / ("default" + mode.substr(mode.empty() ? 0 : 3));
    const auto run = shape::test::run_cli("deform --cad '" + (dir / "box.obj").string() +
                                          "' --schedule 16:1e-3:2 --threads 1 --surface-weight 0 --out '" +
                                          out.string() + "'" + mode);
    ASSERT_EQ(run.status, 0) << run.output;
    EXPECT_EQ(read_json(out / "box.json")["parameters"]["views"], mode.empty() ? 64 : 32) << mode;
  }
}

// The 3D term with one nearest-point query per mirror pair: on a target symmetric about x = 0 and a
// symmetric mesh it is the full term (same value, same gradient up to rounding) on either parity of call;
// on a lopsided target it is not.
TEST(SurfaceAttraction, HalfTheQueriesGiveTheFullTermOnASymmetricTarget) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::make_spherified_cube(15, T, TF);
  const shape::MirrorMap mm = shape::mirror_map(T, TF);
  ASSERT_TRUE(mm.symmetric());
  const Eigen::MatrixXd X = symmetric_shape(T, mm.vertex, 3);
  expect_exact_mirror(X, mm.vertex);
  Eigen::MatrixXd L;
  Eigen::MatrixXi LF;
  lopsided_box(L, LF);
  L *= 0.2;
  const Eigen::MatrixXd B = L.topRows(8);  // the lopsided box's main box alone: symmetric about x = 0
  const Eigen::MatrixXi BF = LF.topRows(12);
  for (int lopsided = 0; lopsided < 2; ++lopsided) {
    const Eigen::MatrixXd& V = lopsided ? L : B;
    const Eigen::MatrixXi& F = lopsided ? LF : BF;
    shape::SurfaceAttraction full(V, F, {}, 0.002), half(V, F, {}, 0.002);
    half.set_mirror(mm.vertex);
    for (int call = 0; call < 2; ++call) {  // both sides of the pairs in turn
      Eigen::MatrixXd gf = Eigen::MatrixXd::Zero(X.rows(), 3), gh = gf;
      const double ef = full.accumulate(X, 1.5, &gf), eh = half.accumulate(X, 1.5, &gh);
      const double de = std::abs(eh - ef) / ef, dg = (gh - gf).norm() / gf.norm();
      if (lopsided) {
        EXPECT_GT(dg, 1e-2) << "call " << call;  // the block on one side is seen from one side only
      } else {
        EXPECT_LT(de, 1e-12) << "call " << call;
        EXPECT_LT(dg, 1e-12) << "call " << call;
        EXPECT_LT((gh - mirrored(gh, mm.vertex)).norm(), 1e-12 * gh.norm());
      }
    }
  }
  shape::SurfaceAttraction term(B, BF, {}, 0.002);
  Eigen::VectorXi bad = mm.vertex;
  bad(0) = 0;  // its partner still maps to it: not an involution
  EXPECT_THROW(term.set_mirror(bad), shape::Error);
  bad(0) = static_cast<int>(bad.size());
  EXPECT_THROW(term.set_mirror(bad), shape::Error);
  term.set_mirror(Eigen::VectorXi::LinSpaced(4, 0, 3));  // an involution, for 4 vertices, not X's
  EXPECT_THROW(term.accumulate(X), shape::Error);
}
