// Deformation: regularizer gradients, a short conversion of a synthetic and of a real car, bad input per car
// in the CLI.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/deform/adam.h"
#include "libshape/deform/camera_angles.h"
#include "libshape/deform/clean_descent.h"
#include "libshape/deform/defect_region.h"
#include "libshape/deform/deform_objective.h"
#include "libshape/deform/deform_options_json.h"
#include "libshape/deform/deform_to_template.h"
#include "libshape/deform/local_repair.h"
#include "libshape/deform/loss_plateau.h"
#include "libshape/deform/mean_box_shape.h"
#include "libshape/deform/mesh_regularizers.h"
#include "libshape/deform/orientation_barrier.h"
#include "libshape/deform/shrink_wrap.h"
#include "libshape/deform/surface_attraction.h"
#include "libshape/deform/untangle.h"
#include "libshape/deform/vertex_parametrization.h"
#include "libshape/eval/mesh_quality.h"
#include "libshape/eval/point_mesh_distance.h"
#include "libshape/io/npy.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/mesh/mesh_info.h"
#include "libshape/pipeline/sha256.h"
#include "libshape/render/camera.h"
#include "libshape/render/mirror_cameras.h"
#include "libshape/synth/thin_part_shapes.h"
#include "libshape/template/load_template.h"
#include "libshape/template/mirror_map.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

namespace {

// A short schedule that still converges on a car: coarse-to-fine, 150 steps, 16 views.
shape::DeformOptions short_options() {
  shape::DeformOptions o;
  o.views = 16;
  o.stages = {{32, 1e-4, 80}, {64, 2.5e-5, 70}};
  // The tests that want the thin path's extras set them (a 512² stage is slow; a restart doubles the
  // conversion, and a short schedule on a box can take the thin path).
  o.thin_stages.clear();
  o.thin_restarts = 0;
  o.thin_polish_steps = 0;
  return o;
}

using shape::test::box;

TEST(MeshRegularizers, GradientsMatchFiniteDifferences) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(3, V, F);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.05);
  for (int i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) V(i, k) += noise(rng);
  const shape::MeshRegularizers reg(static_cast<int>(V.rows()), F);
  for (int which = 0; which < 2; ++which) {
    auto value = [&](const Eigen::MatrixXd& X, Eigen::MatrixXd* g) {
      return which == 0 ? reg.accumulate_laplacian(X, 1.0, g) : reg.accumulate_flatten(X, 1.0, g);
    };
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(V.rows(), 3);
    value(V, &g);
    const Eigen::MatrixXd fd =
        shape::test::central_differences(V, [&](const Eigen::MatrixXd& X) { return value(X, nullptr); });
    ASSERT_GT(fd.norm(), 1e-6);
    EXPECT_LT((g - fd).norm() / fd.norm(), 1e-5) << (which == 0 ? "laplacian" : "flatten");
  }
  // The fine sphere is smooth, every dihedral near π: a tiny loss per edge (4050 edges).
  shape::make_spherified_cube(15, V, F);
  const shape::MeshRegularizers fine(static_cast<int>(V.rows()), F);
  EXPECT_LT(fine.accumulate_flatten(V) / 4050.0, 1e-3);
}

TEST(OrientationBarrier, GradientMatchesFiniteDifferencesAndDescentUnfoldsFaces) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(3, T, F);
  // Jittered, and neighbours swapped: faces between them point against the template's.
  Eigen::MatrixXd V = T;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.08);
  for (int i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) V(i, k) += noise(rng);
  for (int f = 0; f < F.rows(); f += 97) V.row(F(f, 0)).swap(V.row(F(f, 1)));  // neighbours swapped
  const int flipped = shape::count_flipped_faces(T, V, F);
  ASSERT_GT(flipped, 3);
  const shape::OrientationBarrier barrier(T, F, 0.1, 1e-6);
  EXPECT_EQ(barrier.accumulate(T), 0.0);  // the template itself: every cosine is 1
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(V.rows(), 3);
  const double loss = barrier.accumulate(V, 2.0, &g);
  EXPECT_GT(loss, 0.0);
  const Eigen::MatrixXd fd = shape::test::central_differences(
      V, [&](const Eigen::MatrixXd& X) { return 2.0 * barrier.accumulate(X); });
  ASSERT_GT(fd.norm(), 1e-6);
  EXPECT_LT((g - fd).norm() / fd.norm(), 1e-5);
  // The gradient is added to what grad holds.
  Eigen::MatrixXd g2 = Eigen::MatrixXd::Ones(V.rows(), 3);
  barrier.accumulate(V, 2.0, &g2);
  EXPECT_LT((g2 - g - Eigen::MatrixXd::Ones(V.rows(), 3)).norm(), 1e-12);
  // Descent on the barrier alone turns every face the template's way.
  Eigen::MatrixXd X = V;
  for (int it = 0; it < 3000 && barrier.accumulate(X) > 0; ++it) {
    Eigen::MatrixXd step = Eigen::MatrixXd::Zero(X.rows(), 3);
    barrier.accumulate(X, 1.0, &step);
    X -= 1e-3 * step;
  }
  EXPECT_EQ(shape::count_flipped_faces(T, X, F), 0) << "from " << flipped;
  EXPECT_THROW(shape::OrientationBarrier(T, F, 1.0, 1e-6), shape::Error);
  EXPECT_THROW(shape::OrientationBarrier(T, F, 0.1, 0.0), shape::Error);
  Eigen::MatrixXi bad = F;
  bad(0, 0) = static_cast<int>(T.rows());
  EXPECT_THROW(shape::OrientationBarrier(T, bad, 0.1, 1e-6), shape::Error);
  Eigen::MatrixXd flat = T;
  flat.row(F(0, 1)) = flat.row(F(0, 0));
  EXPECT_THROW(shape::OrientationBarrier(flat, F, 0.1, 1e-6), shape::Error);
}

TEST(VertexParametrization, ChainRuleMatchesFiniteDifferences) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::make_spherified_cube(2, T, TF);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 0.7);
  Eigen::MatrixXd V0 = 0.6 * T, displace(T.rows(), 3), centre(1, 3), W(T.rows(), 3);
  V0(0, 1) = 0.0;  // a coordinate on the plane through the origin takes the + side
  for (int i = 0; i < T.rows(); ++i)
    for (int k = 0; k < 3; ++k) displace(i, k) = noise(rng), W(i, k) = noise(rng);
  centre << 0.3, -0.4, 0.1;
  shape::VertexParametrization par(V0);
  EXPECT_EQ(par.vertices(), T.rows());
  // E(V) = Σ W∘V: dE/dV = W, so the pulled-back gradient must match differences of E over the unknowns.
  const auto energy = [&](const Eigen::MatrixXd& d, const Eigen::MatrixXd& c) {
    Eigen::MatrixXd V;
    shape::VertexParametrization p(V0);
    p.forward(d, c, V);
    return (W.array() * V.array()).sum();
  };
  Eigen::MatrixXd V, g_d, g_c;
  par.forward(displace, centre, V);
  par.backward(W, g_d, g_c);
  const Eigen::MatrixXd fd_d =
      shape::test::central_differences(displace, [&](const Eigen::MatrixXd& d) { return energy(d, centre); });
  const Eigen::MatrixXd fd_c =
      shape::test::central_differences(centre, [&](const Eigen::MatrixXd& c) { return energy(displace, c); });
  EXPECT_LT((g_d - fd_d).norm() / fd_d.norm(), 1e-6);
  EXPECT_LT((g_c - fd_c).norm() / fd_c.norm(), 1e-6);
  // Zero unknowns give back the initial shape (but for the clamp to |v₀| ≥ 1e-6); any unknowns stay
  // inside the open unit box.
  par.forward(Eigen::MatrixXd::Zero(T.rows(), 3), Eigen::MatrixXd::Zero(1, 3), V);
  EXPECT_LT((V - V0).cwiseAbs().maxCoeff(), 1.5e-6);
  par.forward(50 * displace, 20 * centre, V);
  EXPECT_LE(V.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_THROW(shape::VertexParametrization(Eigen::MatrixX3d(0, 3)), shape::Error);
  Eigen::MatrixX3d bad = V0;
  bad(2, 2) = std::nan("");
  EXPECT_THROW(shape::VertexParametrization{bad}, shape::Error);
  EXPECT_THROW(par.forward(displace.topRows(3), centre, V), shape::Error);
  EXPECT_THROW(par.backward(W.topRows(3), g_d, g_c), shape::Error);
  shape::VertexParametrization fresh(V0);
  EXPECT_THROW(fresh.backward(W, g_d, g_c), shape::Error);
}

TEST(Adam, MatchesAScalarReferenceAndMinimizesAQuadratic) {
  // The reference: torch.optim.Adam's update written out per scalar.
  const double b1 = 0.5, b2 = 0.99, eps = 1e-8, lr = 0.01;
  Eigen::MatrixXd x(2, 3), g(2, 3);
  x << 1, -2, 3, 0.5, 0, -1;
  std::vector<double> rx(x.data(), x.data() + 6), rm(6, 0.0), rv(6, 0.0);
  shape::Adam adam(b1, b2, eps);
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 1);
  for (int t = 1; t <= 6; ++t) {
    for (int i = 0; i < 6; ++i) g.data()[i] = noise(rng);
    adam.step(x, g, lr);
    for (int i = 0; i < 6; ++i) {
      rm[i] = b1 * rm[i] + (1 - b1) * g.data()[i];
      rv[i] = b2 * rv[i] + (1 - b2) * g.data()[i] * g.data()[i];
      const double mhat = rm[i] / (1 - std::pow(b1, t)), vhat = rv[i] / (1 - std::pow(b2, t));
      rx[i] -= lr * mhat / (std::sqrt(vhat) + eps);
    }
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(x.data()[i], rx[i], 1e-12) << "step " << t;
  }
  EXPECT_EQ(adam.steps(), 6);
  // On E = |x − a|², steps that shrink with the cosine decay settle at a.
  Eigen::MatrixXd y = Eigen::MatrixXd::Zero(1, 3), a(1, 3);
  a << 0.3, -0.2, 0.05;
  shape::Adam opt(0.9, 0.999);
  for (int it = 0; it < 2000; ++it) opt.step(y, 2 * (y - a), shape::cosine_decay_lr(0.02, 0.01, it, 2000));
  EXPECT_LT((y - a).norm(), 1e-3);
  EXPECT_THROW(opt.step(y, Eigen::MatrixXd::Zero(2, 3), 0.01), shape::Error);
  EXPECT_THROW(shape::Adam(1.0, 0.5), shape::Error);
  EXPECT_THROW(shape::Adam(0.5, -0.1), shape::Error);
  EXPECT_DOUBLE_EQ(shape::cosine_decay_lr(0.01, 0.1, 0, 50), 0.01);
  EXPECT_DOUBLE_EQ(shape::cosine_decay_lr(0.01, 0.1, 49, 50), 0.001);
  EXPECT_NEAR(shape::cosine_decay_lr(0.01, 0.1, 1, 3), 0.0055, 1e-15);
}

TEST(DeformObjective, FlipLeftRightMirrorsEveryRow) {
  const std::vector<double> image = {0, 1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(shape::flip_left_right(image, 3), (std::vector<double>{2, 1, 0, 5, 4, 3, 8, 7, 6}));
  EXPECT_EQ(shape::flip_left_right(shape::flip_left_right(image, 3), 3), image);
  EXPECT_THROW(shape::flip_left_right(image, 2), shape::Error);
  EXPECT_THROW(shape::flip_left_right(image, 0), shape::Error);
}

TEST(DeformObjective, GradientMatchesFiniteDifferences) {
  // A box CAD inside a coarse, jittered sphere: every term is active (silhouettes overlap partly, the
  // vertices lie outside the convex target, so the 3D term is smooth).
  Eigen::MatrixXd B, T;
  Eigen::MatrixXi BF, TF;
  box({0.25, 0.15, 0.35}, B, BF);
  shape::make_spherified_cube(2, T, TF);
  const Eigen::MatrixXd S = T;  // the orientation barrier's reference: the faces before the jitter
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(0.45, 0.55);
  for (int i = 0; i < T.rows(); ++i) T.row(i) *= jitter(rng) / T.row(i).norm();
  const shape::DeformObjectiveWeights w{0.05, 0.01, 0.5, 0.01, 0.2, 0.999};
  shape::DeformObjective obj(B, BF, S, TF, shape::sphere_cameras(3, 2.732, 15.0), w, {});
  Eigen::MatrixXd g;
  EXPECT_THROW(obj.evaluate(T, {0}, g), shape::Error);  // before set_stage
  // The double-precision reference rasterizer: the float SIMD path's rounding would swamp differences at
  // this step (its own gradient is checked on every path in tests/test_soft_rasterize.cpp).
  obj.set_stage(32, 2e-3, 1e-4, shape::SoftRasterPath::Scalar);
  const std::vector<int> views = {2, 0, 1, 0};
  const shape::DeformLoss L = obj.evaluate(T, views, g);
  EXPECT_GT(L.iou, 0.01);
  EXPECT_GT(L.surface, 0.0);
  EXPECT_GT(L.orientation, 0.0);  // margin 0.999: the jittered faces lean enough to be penalized
  EXPECT_NEAR(L.total,
              L.iou + w.laplacian * L.laplacian + w.flatten * L.flatten + w.surface * L.surface +
                  w.orientation * L.orientation,
              1e-15);
  Eigen::MatrixXd scratch;
  const Eigen::MatrixXd fd = shape::test::central_differences(
      T, [&](const Eigen::MatrixXd& X) { return obj.evaluate(X, views, scratch).total; });
  EXPECT_LT((g - fd).norm() / fd.norm(), 1e-3);
  // The output is overwritten, not accumulated.
  Eigen::MatrixXd g2 = Eigen::MatrixXd::Constant(T.rows(), 3, 7.0);
  obj.evaluate(T, views, g2);
  EXPECT_EQ(g2, g);
  EXPECT_THROW(obj.evaluate(T, {}, g), shape::Error);
  EXPECT_THROW(obj.evaluate(T, {3}, g), shape::Error);
  EXPECT_THROW(obj.evaluate(T.topRows(5), {0}, g), shape::Error);
  EXPECT_THROW(obj.set_stage(0, 1e-4, 1e-4), shape::Error);
  EXPECT_THROW(shape::DeformObjective(B, BF, T, TF, {}, w, {}), shape::Error);
  auto bad = w;
  bad.flatten = -1;
  EXPECT_THROW(shape::DeformObjective(B, BF, T, TF, shape::sphere_cameras(3, 2.732, 15.0), bad, {}),
               shape::Error);
  // A template with a degenerate face has no reference orientation there: refused only when the barrier
  // is weighted, at construction or when the weight is first raised.
  Eigen::MatrixXd flat = S;
  flat.row(TF(0, 1)) = flat.row(TF(0, 0));
  auto unweighted = w;
  unweighted.orientation = 0;
  shape::DeformObjective plain(B, BF, flat, TF, shape::sphere_cameras(3, 2.732, 15.0), unweighted, {});
  plain.set_stage(32, 2e-3, 1e-4);
  EXPECT_EQ(plain.evaluate(T, views, g).orientation, 0.0);
  EXPECT_THROW(plain.set_orientation_weight(0.01), shape::Error);
  EXPECT_THROW(shape::DeformObjective(B, BF, flat, TF, shape::sphere_cameras(3, 2.732, 15.0), w, {}),
               shape::Error);
}

TEST(SurfaceAttraction, GradientMatchesFiniteDifferences) {
  // Outside a convex target the distance is smooth, so central differences apply.
  Eigen::MatrixXd T, X;
  Eigen::MatrixXi TF, XF;
  shape::make_spherified_cube(4, T, TF);
  shape::make_spherified_cube(2, X, XF);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> scale(1.05, 1.6);
  for (int i = 0; i < X.rows(); ++i) X.row(i) *= scale(rng);
  const double eps = 0.05;
  shape::SurfaceAttraction term(T, TF, {}, eps);
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(X.rows(), 3);
  EXPECT_GT(term.accumulate(X, 2.0, &g), 0.0);
  const Eigen::MatrixXd fd =
      shape::test::central_differences(X, [&](const Eigen::MatrixXd& Y) { return 2.0 * term.accumulate(Y); });
  EXPECT_LT((g - fd).norm() / fd.norm(), 1e-6);
  // Vertices on the target cost nothing and feel no pull.
  Eigen::MatrixXd g0 = Eigen::MatrixXd::Zero(T.rows(), 3);
  EXPECT_NEAR(term.accumulate(T, 1.0, &g0), 0.0, 1e-12);
  EXPECT_LT(g0.norm(), 1e-9);
  EXPECT_THROW(shape::SurfaceAttraction(T, TF, {}, 0.0), shape::Error);
  Eigen::MatrixXd wrong = Eigen::MatrixXd::Zero(2, 3);
  EXPECT_THROW(term.accumulate(X, 1.0, &wrong), shape::Error);
}

TEST(DeformToTemplate, SurfaceTermFillsAHollowNoSilhouetteSees) {
  // A 4 × 2 × 2 box with a pit 2 × 1.2 wide and 1 deep in its top: every view's silhouette is the box's,
  // so silhouettes alone span the pit's opening; the 3D term draws the surface into it.
  Eigen::MatrixXd V(16, 3);
  V << -2, -1, -1, 2, -1, -1, 2, -1, 1, -2, -1, 1,     // bottom corners
      -2, 1, -1, 2, 1, -1, 2, 1, 1, -2, 1, 1,          // top corners
      -1, 1, -0.6, 1, 1, -0.6, 1, 1, 0.6, -1, 1, 0.6,  // the pit's rim
      -1, 0, -0.6, 1, 0, -0.6, 1, 0, 0.6, -1, 0, 0.6;  // its floor
  std::vector<Eigen::Vector3i> tris;
  const auto quad = [&](int a, int b, int c, int d) { tris.push_back({a, b, c}), tris.push_back({a, c, d}); };
  quad(0, 1, 2, 3), quad(0, 1, 5, 4), quad(1, 2, 6, 5), quad(2, 3, 7, 6), quad(3, 0, 4, 7);  // bottom, sides
  quad(4, 5, 9, 8), quad(5, 6, 10, 9), quad(6, 7, 11, 10), quad(7, 4, 8, 11);                // top frame
  quad(8, 9, 13, 12), quad(9, 10, 14, 13), quad(10, 11, 15, 14), quad(11, 8, 12, 15);        // pit walls
  quad(12, 13, 14, 15);                                                                      // pit floor
  Eigen::MatrixXi F(static_cast<int>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i) F.row(static_cast<int>(i)) = tris[i].transpose();
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  auto o = short_options();
  double mean_distance[2];
  for (int with = 0; with < 2; ++with) {
    o.surface_weight = with ? 1.0 : 0.0;
    const auto r = shape::deform_to_template(V, F, T, TF, o);
    EXPECT_EQ(r.surface_faces > 0, with == 1);
    EXPECT_TRUE(shape::mesh_info(r.V, r.F).closed);
    mean_distance[with] = shape::point_mesh_distances(r.V, V, F).mean();
  }
  EXPECT_LT(mean_distance[1], 0.7 * mean_distance[0]) << mean_distance[0] << " → " << mean_distance[1];
}

TEST(DeformToTemplate, FitsABoxAndKeepsTheTopology) {
  Eigen::MatrixXd V, T;
  Eigen::MatrixXi F, TF;
  box({0.9, 0.6, 2.0}, V, F);
  shape::load_template("", T, TF);
  const auto r = shape::deform_to_template(V, F, T, TF, short_options());
  EXPECT_EQ(r.F, TF);
  EXPECT_EQ(r.V.rows(), T.rows());
  EXPECT_NEAR(r.scale, 1.0 / 4.0, 1e-12);
  EXPECT_GT(r.train_iou, 0.9);  // a smooth sphere cannot take the box's sharp edges
  EXPECT_TRUE(shape::mesh_info(r.V, r.F).closed);
  // Back in the CAD frame, metres (a normalization left undone would be off by the factor 4): nearly all
  // vertices within the box grown by 10%, and some near each of its faces.
  const Eigen::Array3d h(0.9, 0.6, 2.0);
  int outside = 0;
  Eigen::Array3d reach = Eigen::Array3d::Zero();
  for (int i = 0; i < r.V.rows(); ++i) {
    const Eigen::Array3d a = r.V.row(i).transpose().array().abs();
    outside += (a > 1.1 * h).any();
    reach = reach.max(a / h);
  }
  // A few thin spikes at the box's edges survive the short schedule (27 of 1352 measured): sub-pixel at 64².
  EXPECT_LT(outside, r.V.rows() / 20) << outside << " vertices outside the grown box";
  EXPECT_TRUE((reach > 0.95).all()) << reach.transpose();
}

// A body on four block wheels, y up: the wheels' inner sides face the car's centre, away from the
// template's sides whose vertices cover them, so an unguarded conversion folds there.
void block_car(Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  V.resize(0, 3);
  F.resize(0, 3);
  const auto add = [&](const Eigen::Vector3d& half, const Eigen::Vector3d& at) {
    box(half, B, BF);
    const Eigen::Index n = V.rows(), m = F.rows();
    V.conservativeResize(n + B.rows(), 3);
    F.conservativeResize(m + BF.rows(), 3);
    V.bottomRows(B.rows()) = B.rowwise() + at.transpose();
    F.bottomRows(BF.rows()) = BF.array() + static_cast<int>(n);
  };
  add({0.8, 0.3, 2.0}, {0, 0.6, 0});
  for (double x : {-0.8, 0.8})
    for (double z : {-1.4, 1.4}) add({0.15, 0.225, 0.35}, {x, 0.225, z});
}

TEST(DeformToTemplate, OrientationBarrierAndRepairLeaveNoFlippedFace) {
  Eigen::MatrixXd V, T;
  Eigen::MatrixXi F, TF;
  block_car(V, F);
  shape::load_template("", T, TF);
  auto o = short_options();
  o.orientation_weight = 0;
  o.orientation_repair_rounds = 0;
  // Barrier and orientation repair off: the final repair (deform/untangle.h, on by default) finds the
  // folds and removes them all.
  const auto folded = shape::deform_to_template(V, F, T, TF, o);
  const int flipped = folded.untangle.flipped_before;
  ASSERT_GT(flipped, 5) << "the block car no longer folds without the barrier: the test shows nothing";
  EXPECT_EQ(folded.flipped_before_repair, flipped);
  EXPECT_EQ(folded.repair_steps, 0);
  EXPECT_TRUE(folded.untangle.clean());
  EXPECT_EQ(shape::count_flipped_faces(T, folded.V, TF), 0);
  EXPECT_EQ(shape::count_self_intersections(folded.V, TF), 0);
  EXPECT_GT(folded.untangle.moved_vertices, 0);
  EXPECT_GT(folded.untangle.max_displacement, 0);
  // The orientation repair alone (the final repair off): more steps until nothing is flipped.
  o.orientation_repair_rounds = 3;
  o.untangle_rounds = 0;
  const auto repaired = shape::deform_to_template(V, F, T, TF, o);
  EXPECT_EQ(repaired.flipped_before_repair, flipped);
  EXPECT_GT(repaired.repair_steps, 0);
  EXPECT_EQ(repaired.iterations, folded.iterations + repaired.repair_steps);
  EXPECT_EQ(shape::count_flipped_faces(T, repaired.V, TF), 0);
  EXPECT_EQ(repaired.untangle.flipped_before, 0);
  EXPECT_GT(repaired.train_iou, folded.train_iou - 0.01);
  // The default barrier during the stages: nothing left for either repair.
  const auto guarded = shape::deform_to_template(V, F, T, TF, short_options());
  EXPECT_EQ(shape::count_flipped_faces(T, guarded.V, TF), 0);
  EXPECT_EQ(guarded.untangle.flipped_before, 0);
  EXPECT_EQ(guarded.untangle.moved_vertices, 0);
  EXPECT_LT(guarded.flipped_before_repair, flipped);
  EXPECT_GT(guarded.train_iou, folded.train_iou - 0.01);
}

TEST(DeformToTemplate, StartsFromAGivenShapeScaledToTheBox) {
  Eigen::MatrixXd V, T;
  Eigen::MatrixXi F, TF;
  box({0.9, 0.6, 2.0}, V, F);
  shape::load_template("", T, TF);
  // A symmetric, car-like start: the template stretched and shifted (only its shape in its box is used).
  Eigen::MatrixXd S = T;
  S.col(0) *= 3.0;
  S.col(2) *= 7.0;
  S.col(1) = S.col(1).array() + 5.0;
  auto o = short_options();
  o.init = shape::DeformInit::Shape;
  o.init_shape = {S, "start.obj", "0"};
  for (auto& stage : o.stages) stage.iterations = 0;
  o.orientation_repair_rounds = 0;
  const auto r = shape::deform_to_template(V, F, T, TF, o);
  // No step: the start itself, centred on the box and scaled per axis to 0.9 of its half extents.
  const Eigen::RowVector3d lo = S.colwise().minCoeff(), hi = S.colwise().maxCoeff();
  const Eigen::RowVector3d half(0.9, 0.6, 2.0);
  for (int i = 0; i < S.rows(); ++i)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(r.V(i, k),
                  (S(i, k) - 0.5 * (lo[k] + hi[k])) / (0.5 * (hi[k] - lo[k])) * o.init_fill * half[k], 1e-9);
  // Recorded by file and hash, not by its vertices.
  const nlohmann::json j = o;
  EXPECT_EQ(j["init"], "shape");
  EXPECT_EQ(j["init_shape"], (nlohmann::json{{"file", "start.obj"}, {"sha256", "0"}}));
  o.init_shape.V = S.topRows(10);
  EXPECT_THROW(shape::deform_to_template(V, F, T, TF, o), shape::Error);  // not the template's vertex count
  o.init_shape.V = Eigen::MatrixXd::Zero(T.rows(), 3);
  EXPECT_THROW(shape::validate_deform_options(o), shape::Error);  // a flat box
}

TEST(MeanBoxShape, AveragesMeshesScaledToTheUnitBox) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  // Two cars of one shape, different sizes and places, and one of another: sizes do not weigh.
  Eigen::MatrixXd A = T, B = T, C = T;
  A.col(2) *= 2.3;
  B = (A * 1.7).rowwise() + Eigen::RowVector3d(4, -2, 9);
  C.col(1) = C.col(1).array().cube();
  Eigen::MatrixXd mean;
  shape::mean_box_shape({A, B, C}, mean);
  const auto unit = [](const Eigen::MatrixXd& V) {
    const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
    return Eigen::MatrixXd((V.rowwise() - 0.5 * (lo + hi)).array().rowwise() / (hi - lo).array());
  };
  EXPECT_LT((mean - (2 * unit(A) + unit(C)) / 3).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE(mean.cwiseAbs().maxCoeff(), 0.5 + 1e-12);
  EXPECT_THROW(shape::mean_box_shape({}, mean), shape::Error);
  EXPECT_THROW(shape::mean_box_shape({A, A.topRows(10)}, mean), shape::Error);
  Eigen::MatrixXd flat = A;
  flat.col(0).setZero();
  EXPECT_THROW(shape::mean_box_shape({A, flat}, mean), shape::Error);
  try {
    shape::mean_box_shape({A, flat}, mean, {"a.obj", "flat.obj"});
    ADD_FAILURE() << "a flat mesh was averaged";
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("flat.obj"), std::string::npos) << e.what();
  }
  EXPECT_THROW(shape::mean_box_shape({A}, mean, {"a.obj", "b.obj"}), shape::Error);
  Eigen::MatrixXd nan = A;
  nan(3, 1) = std::nan("");
  EXPECT_THROW(shape::mean_box_shape({nan}, mean), shape::Error);
  // The CLI writes it, and refuses to replace a file.
  shape::test::TempDir dir("mean-shape");
  std::filesystem::create_directories(dir / "meshes");
  shape::write_obj(dir / "meshes" / "a.obj", A, TF);
  shape::write_obj(dir / "meshes" / "c.obj", C, TF);
  const std::string cmd =
      "mean-shape --meshes '" + (dir / "meshes").string() + "' --out '" + (dir / "mean.obj").string() + "'";
  const auto run = shape::test::run_cli(cmd);
  ASSERT_EQ(run.status, 0) << run.output;
  Eigen::MatrixXd M;
  Eigen::MatrixXi MF;
  shape::read_mesh(dir / "mean.obj", M, MF);
  EXPECT_EQ(MF, TF);
  EXPECT_LT((M - (unit(A) + unit(C)) / 2).cwiseAbs().maxCoeff(), 1e-6);  // as written to the file
  const auto again = shape::test::run_cli(cmd);
  EXPECT_NE(again.status, 0);
  EXPECT_NE(again.output.find("mean.obj: exists"), std::string::npos) << again.output;
  // A second pass starts from it; the record names the file and its hash.
  Eigen::MatrixXd cad;
  Eigen::MatrixXi cadF;
  box({0.9, 0.6, 2.0}, cad, cadF);
  std::filesystem::create_directories(dir / "cad");
  shape::write_obj(dir / "cad" / "box.obj", cad, cadF);
  const std::string deform = "deform --cad '" + (dir / "cad").string() + "' --schedule 16:1e-3:2 --views 4 " +
                             "--threads 1 --surface-weight 0 --init-mesh '";
  const auto pass2 = shape::test::run_cli(deform + (dir / "mean.obj").string() + "' --out '" +
                                          (dir / "pass2").string() + "'");
  ASSERT_EQ(pass2.status, 0) << pass2.output;
  std::ifstream in(dir / "pass2" / "box.json");
  const nlohmann::json rec = nlohmann::json::parse(in);
  EXPECT_EQ(rec["parameters"]["init"], "shape");
  EXPECT_EQ(rec["parameters"]["init_shape"]["sha256"], shape::sha256_file(dir / "mean.obj"));
  const auto missing = shape::test::run_cli(deform + (dir / "none.obj").string() + "' --out '" +
                                            (dir / "pass3").string() + "'");
  EXPECT_NE(missing.status, 0);
  EXPECT_NE(missing.output.find("none.obj"), std::string::npos) << missing.output;
}

TEST(DeformToTemplate, IsDeterministic) {
  Eigen::MatrixXd V, T;
  Eigen::MatrixXi F, TF;
  box({0.9, 0.6, 2.0}, V, F);
  shape::load_template("", T, TF);
  auto o = short_options();
  o.views_per_iteration = 5;
  o.stages = {{32, 4e-4, 20}};
  const auto a = shape::deform_to_template(V, F, T, TF, o);
  const auto b = shape::deform_to_template(V, F, T, TF, o);
  EXPECT_EQ(a.V, b.V);
  o.seed = 1;
  EXPECT_NE(shape::deform_to_template(V, F, T, TF, o).V, a.V);
}

TEST(DeformToTemplate, RejectsBadInput) {
  Eigen::MatrixXd V, T;
  Eigen::MatrixXi F, TF;
  shape::load_template("", T, TF);
  box({1, 1, 1}, V, F);
  Eigen::MatrixXd Vnan = V;
  Vnan(3, 1) = std::nan("");
  EXPECT_THROW(shape::deform_to_template(Vnan, F, T, TF, short_options()), shape::Error);
  Eigen::MatrixXd Vflat = Eigen::MatrixXd::Zero(8, 3);
  EXPECT_THROW(shape::deform_to_template(Vflat, F, T, TF, short_options()), shape::Error);
  EXPECT_THROW(shape::deform_to_template(V, Eigen::MatrixXi(0, 3), T, TF, short_options()), shape::Error);
  // A template with a hole.
  EXPECT_THROW(shape::deform_to_template(V, F, T, TF.topRows(TF.rows() - 1), short_options()), shape::Error);
  auto o = short_options();
  o.stages.clear();
  EXPECT_THROW(shape::deform_to_template(V, F, T, TF, o), shape::Error);
  o = short_options();
  o.surface_weight = -1;
  EXPECT_THROW(shape::deform_to_template(V, F, T, TF, o), shape::Error);
  o.surface_weight = 1;
  o.surface_epsilon = 0;
  EXPECT_THROW(shape::deform_to_template(V, F, T, TF, o), shape::Error);
  for (double lr : {std::nan(""), -0.01, HUGE_VAL}) {
    o = short_options();
    o.lr = lr;
    EXPECT_THROW(shape::deform_to_template(V, F, T, TF, o), shape::Error) << "lr " << lr;
  }
}

TEST(DeformToTemplate, ConvertsARealCar) {
  SHAPEKIT_REQUIRE_SHARED();
  Eigen::MatrixXd V, T;
  Eigen::MatrixXi F, TF;
  shape::read_mesh(shape::test::apollo_dir() / "car_models_json" / "aodi-a6.json", V, F);
  shape::load_template("", T, TF);
  const auto r = shape::deform_to_template(V, F, T, TF, short_options());
  // 150 steps: short of the full schedule's ~0.95, far above the initial ellipsoid's.
  EXPECT_GT(r.train_iou, 0.88);
  EXPECT_LT(r.iou_loss, 0.12);
  EXPECT_TRUE(shape::mesh_info(r.V, r.F).closed);
}

TEST(ThinPartShapes, AreThinDeterministicAndWellFormed) {
  const auto shapes = shape::make_thin_part_shapes();
  ASSERT_EQ(shapes.size(), 3u);
  const auto again = shape::make_thin_part_shapes();
  for (size_t i = 0; i < shapes.size(); ++i) {
    const auto& s = shapes[i];
    EXPECT_EQ(s.V, again[i].V) << s.name;
    ASSERT_GT(s.F.rows(), 0) << s.name;
    EXPECT_TRUE(s.V.allFinite()) << s.name;
    EXPECT_GE(s.F.minCoeff(), 0);
    EXPECT_LT(s.F.maxCoeff(), s.V.rows());
  }
  // Thin: the aircraft's silhouette from the front (along its length) and the motorbike's from above
  // fill little of their bounding squares, a closed body much more.
  const auto fill = [](const shape::ThinPartShape& s, double elevation, double azimuth) {
    const Eigen::RowVector3d lo = s.V.colwise().minCoeff(), hi = s.V.colwise().maxCoeff();
    const Eigen::MatrixXd V = (s.V.rowwise() - 0.5 * (lo + hi)) / (hi - lo).maxCoeff();
    const auto m =
        shape::hard_silhouette(V, s.F, shape::look_at_camera(2.732, elevation, azimuth, 15.0), 128);
    double a = 0;
    for (double x : m) a += x;
    return a / static_cast<double>(m.size());
  };
  EXPECT_LT(fill(shapes[0], 0, 0), 0.04) << "aircraft, front";
  EXPECT_LT(fill(shapes[1], 89, 0), 0.08) << "motorbike, top";
  EXPECT_GT(fill(shapes[2], 0, 90), 0.08) << "car, side";
}

// One 40-step stage at 32² and a coarse outer surface: the thin-part tests' options.
shape::DeformOptions one_stage_options() {
  auto o = short_options();
  o.stages = {{32, 1e-4, 40}};
  o.surface_views = 24;
  o.surface_resolution = 128;
  return o;
}

// The thin-part tests' options with a bar the aircraft's one round ends below: the thin path, no repeat.
shape::DeformOptions thin_path_options() {
  auto o = one_stage_options();
  o.repeat_below_iou = 0.95;
  o.max_stage_repeats = 0;
  return o;
}

TEST(DeformToTemplate, RepeatsStagesOnlyWhileFarFromConverged) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  auto o = one_stage_options();
  // The aircraft's wings are not carved out of the ellipsoid in 40 steps: the stage repeats, gaining.
  const auto air = shape::make_thin_part_shapes()[0];
  o.repeat_below_iou = 0.95;
  const auto r = shape::deform_to_template(air.V, air.F, T, TF, o);
  ASSERT_GE(r.stage_iou.size(), 2u);
  EXPECT_EQ(r.iterations - r.repair_steps, 40 * static_cast<int>(r.stage_iou.size()));
  EXPECT_GT(r.stage_iou.back(), r.stage_iou.front() + 0.02);
  EXPECT_LE(r.stage_iou.size(), 4u);  // max_stage_repeats = 3
  // Below the bar the thin-part regularizer weights take over after the first round: with them set to
  // the normal weights, the first round is the same and the result is not.
  EXPECT_TRUE(r.thin_parts);
  auto same = o;
  same.thin_laplacian_weight = o.laplacian_weight;
  same.thin_flatten_weight = o.flatten_weight;
  const auto s = shape::deform_to_template(air.V, air.F, T, TF, same);
  EXPECT_TRUE(s.thin_parts);
  EXPECT_EQ(s.stage_iou.front(), r.stage_iou.front());
  EXPECT_GT((s.V - r.V).cwiseAbs().maxCoeff(), 1e-6);
  // A box passes a low bar at once: one round, and the same result as without the test, whatever the
  // thin-part weights.
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  box({0.9, 0.6, 2.0}, B, BF);
  o.repeat_below_iou = 0.5;
  const auto a = shape::deform_to_template(B, BF, T, TF, o);
  EXPECT_EQ(a.stage_iou.size(), 1u);
  EXPECT_FALSE(a.thin_parts);
  auto wild = o;
  wild.thin_laplacian_weight = 10;
  wild.thin_flatten_weight = 0;
  EXPECT_EQ(shape::deform_to_template(B, BF, T, TF, wild).V, a.V);
  o.repeat_below_iou = 0;
  const auto b = shape::deform_to_template(B, BF, T, TF, o);
  EXPECT_TRUE(b.stage_iou.empty());
  EXPECT_EQ(a.V, b.V);
  o.repeat_below_iou = 1.5;
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, o), shape::Error);
}

TEST(DeformToTemplate, ThinStagesRunOnlyOnThinParts) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  auto o = thin_path_options();
  const auto air = shape::make_thin_part_shapes()[0];
  const auto r = shape::deform_to_template(air.V, air.F, T, TF, o);
  ASSERT_TRUE(r.thin_parts);
  // The aircraft runs the thin stages after the schedule, once each, measured as the schedule's are.
  auto thin = o;
  thin.thin_stages = {{64, 2.5e-5, 20}, {48, 5e-5, 10}};
  const auto t = shape::deform_to_template(air.V, air.F, T, TF, thin);
  EXPECT_EQ(t.stage_steps, (std::vector<int>{40, 20, 10}));
  EXPECT_EQ(t.stage_iou.size(), 3u);
  EXPECT_EQ(t.stage_iou.front(), r.stage_iou.front());
  EXPECT_EQ(t.iterations - t.repair_steps, 70);
  EXPECT_GT((t.V - r.V).cwiseAbs().maxCoeff(), 1e-6);
  // Their own views replace the schedule's: a different result again, still finite and scored on them.
  thin.thin_views = 16;
  const auto v = shape::deform_to_template(air.V, air.F, T, TF, thin);
  EXPECT_EQ(v.stage_steps, t.stage_steps);
  EXPECT_EQ(v.stage_iou.front(), t.stage_iou.front());
  EXPECT_GT((v.V - t.V).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_TRUE(v.V.allFinite());
  EXPECT_GT(v.train_iou, 0.3);
  // A box never ends a round below the bar: neither the thin stages nor their views change anything.
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  box({0.9, 0.6, 2.0}, B, BF);
  o.repeat_below_iou = 0.5;
  thin.repeat_below_iou = 0.5;
  const auto a = shape::deform_to_template(B, BF, T, TF, o);
  ASSERT_FALSE(a.thin_parts);
  const auto b = shape::deform_to_template(B, BF, T, TF, thin);
  EXPECT_EQ(b.V, a.V);
  EXPECT_EQ(b.stage_steps, a.stage_steps);
  // Out of range: refused naming the option.
  thin.thin_stages = {{2, 1e-4, 10}};
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, thin), shape::Error);
  thin.thin_stages = {{64, 1e-4, 10}};
  thin.thin_viewing_angle_deg = 90;
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, thin), shape::Error);
}

TEST(DeformToTemplate, ThinRestartsKeepTheRunOfTheHighestTrainingIoU) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  auto o = thin_path_options();
  o.thin_stages = {{64, 2.5e-5, 10}};
  o.seed = 7;
  const auto air = shape::make_thin_part_shapes()[0];
  auto restarted = o;
  restarted.thin_restarts = 3;
  const auto r = shape::deform_to_template(air.V, air.F, T, TF, restarted);
  // The reference: each seed converted alone; the result is the one of the highest training IoU.
  ASSERT_EQ(r.runs.size(), 4u);
  int best = -1, kept = 0;
  double wall = 0;
  std::vector<shape::DeformResult> alone;
  for (int k = 0; k < 4; ++k) {
    auto single = o;
    single.seed = 7 + k;
    alone.push_back(shape::deform_to_template(air.V, air.F, T, TF, single));
    EXPECT_TRUE(alone[k].runs.empty());
    wall += alone[k].seconds;
    EXPECT_EQ(r.runs[k].seed, 7u + k);
    EXPECT_EQ(r.runs[k].train_iou, alone[k].train_iou);
    EXPECT_EQ(r.runs[k].thin_parts, alone[k].thin_parts);
    kept += r.runs[k].kept;
    if (alone[k].thin_parts && (best < 0 || alone[k].train_iou > alone[best].train_iou)) best = k;
  }
  ASSERT_TRUE(alone[0].thin_parts);  // restarts follow a first run that took the thin path
  EXPECT_EQ(kept, 1);
  EXPECT_NE(best, 0);  // with this seed a restart wins (the third): keeping the first run would fail
  EXPECT_NE(best, 3);  // and so would keeping the last
  EXPECT_TRUE(r.runs[best].kept);
  EXPECT_EQ(r.V, alone[best].V);
  EXPECT_EQ(r.train_iou, alone[best].train_iou);
  EXPECT_EQ(r.stage_iou, alone[best].stage_iou);
  // The times are all runs' (measured again, so not equal; the wall, since the calling thread's CPU share of
  // the renders varies with the machine's load): the kept run's alone would be about a quarter.
  EXPECT_GT(r.seconds, 0.5 * wall);
  EXPECT_GT(r.cpu_seconds, 0);
  // The seeds give different runs, so there was something to choose from.
  EXPECT_GT((alone[1].V - alone[0].V).cwiseAbs().maxCoeff(), 1e-6);
  // Deterministic; a box takes no thin path and is converted once, as without restarts.
  EXPECT_EQ(shape::deform_to_template(air.V, air.F, T, TF, restarted).V, r.V);
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  box({0.9, 0.6, 2.0}, B, BF);
  o.repeat_below_iou = restarted.repeat_below_iou = 0.5;
  const auto b = shape::deform_to_template(B, BF, T, TF, restarted);
  EXPECT_TRUE(b.runs.empty());
  EXPECT_EQ(b.V, shape::deform_to_template(B, BF, T, TF, o).V);
  restarted.thin_restarts = -1;
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, restarted), shape::Error);
}

TEST(DeformToTemplate, ThinPartsEndWithACleanDescent) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  auto o = thin_path_options();
  const auto air = shape::make_thin_part_shapes()[0];
  const auto plain = shape::deform_to_template(air.V, air.F, T, TF, o);
  ASSERT_TRUE(plain.thin_parts);
  ASSERT_TRUE(plain.untangle.clean());
  EXPECT_EQ(plain.polish.steps, 0);
  auto polished = o;
  polished.thin_polish_steps = 20;
  const auto p = shape::deform_to_template(air.V, air.F, T, TF, polished);
  // The same conversion up to the final repair, then 20 more steps that lower the loss and stay clean.
  EXPECT_EQ(p.untangle.flipped_before, plain.untangle.flipped_before);
  EXPECT_EQ(p.polish.steps, 20);
  EXPECT_EQ(p.iterations, plain.iterations + 20);
  EXPECT_LT(p.polish.loss_after, p.polish.loss_before);
  EXPECT_GT((p.V - plain.V).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(shape::count_flipped_faces(T, p.V, TF), 0);
  EXPECT_EQ(shape::count_self_intersections(p.V, TF), 0);
  // A box takes no thin path: no descent, the same result.
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  box({0.9, 0.6, 2.0}, B, BF);
  o.repeat_below_iou = polished.repeat_below_iou = 0.5;
  const auto b = shape::deform_to_template(B, BF, T, TF, polished);
  EXPECT_EQ(b.polish.steps, 0);
  EXPECT_EQ(b.V, shape::deform_to_template(B, BF, T, TF, o).V);
  polished.thin_polish_lr = 0;
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, polished), shape::Error);
}

// Checks that untangle's result is clean, by eval's counters, and its figures are those of (V, out).
void expect_clean_repair(const shape::UntangleResult& r, const Eigen::MatrixXd& V, const Eigen::MatrixXd& out,
                         const Eigen::MatrixXi& F, const Eigen::MatrixXd& T) {
  EXPECT_TRUE(r.clean());
  EXPECT_EQ(shape::count_self_intersections(out, F), 0);
  EXPECT_EQ(shape::count_flipped_faces(T, out, F), 0);
  int moved = 0;
  double largest = 0;
  for (Eigen::Index v = 0; v < V.rows(); ++v)
    if (out.row(v) != V.row(v)) ++moved, largest = std::max(largest, (out.row(v) - V.row(v)).norm());
  EXPECT_EQ(r.moved_vertices, moved);
  EXPECT_EQ(r.max_displacement, largest);
  EXPECT_GT(r.faces, 0);
  EXPECT_GT(r.rounds, 0);
}

// Checks that X is exactly mirror-symmetric about x = 0 under the vertex map `mirror`.
void expect_mirror_symmetric(const Eigen::MatrixXd& X, const Eigen::VectorXi& mirror) {
  for (Eigen::Index v = 0; v < X.rows(); ++v) {
    const int m = mirror[v];
    EXPECT_EQ(X(v, 0), -X(m, 0));
    EXPECT_EQ(X(v, 1), X(m, 1));
    EXPECT_EQ(X(v, 2), X(m, 2));
  }
}

TEST(Untangle, LeavesACleanMeshBitForBit) {
  Eigen::MatrixXd T, out;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi mirror = shape::mirror_map(T, F).vertex;
  // The template, and the template stretched like a car and squashed like a wing: clean, untouched.
  Eigen::MatrixXd W = T;
  W.col(0) *= 0.4, W.col(1) *= 0.02, W.col(2) *= 1.1;
  for (const Eigen::MatrixXd* V : {&T, &W}) {
    out.setConstant(T.rows(), 3, 7.0);  // overwritten
    const auto r = shape::untangle(*V, F, T, mirror, {}, out);
    EXPECT_EQ(out, *V);
    EXPECT_TRUE(r.clean());
    EXPECT_EQ(r.rounds, 0);
    EXPECT_EQ(r.faces, 0);
    EXPECT_EQ(r.moved_vertices, 0);
    EXPECT_EQ(r.max_displacement, 0);
    EXPECT_EQ(shape::describe_repair(r), "");  // nothing to say in the log
    EXPECT_EQ(shape::untangle_warning(r), "");
  }
}

TEST(Untangle, RepairsAFoldedFaceWithABoundedMove) {
  Eigen::MatrixXd T, out;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi none;
  // A vertex slid on the sphere past one of its neighbours: the faces between turn over (a fold).
  const int k = 100;
  int nb = -1;
  for (Eigen::Index f = 0; f < F.rows() && nb < 0; ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) == k) nb = F(f, (c + 1) % 3);
  Eigen::MatrixXd V = T;
  const Eigen::RowVector3d p = T.row(nb) + 0.6 * (T.row(nb) - T.row(k));
  V.row(k) = p * (T.row(k).norm() / p.norm());
  const double push = (V.row(k) - T.row(k)).norm();
  ASSERT_GT(shape::count_flipped_faces(T, V, F), 0);
  shape::UntangleOptions o;
  o.rounds = 0;  // off: unchanged, the defects counted
  auto r = shape::untangle(V, F, T, none, o, out);
  EXPECT_EQ(out, V);
  EXPECT_EQ(r.flipped, shape::count_flipped_faces(T, V, F));
  EXPECT_EQ(r.self_intersections, shape::count_self_intersections(V, F));
  EXPECT_FALSE(r.clean());
  r = shape::untangle(V, F, T, none, {}, out);
  EXPECT_EQ(r.flipped_before, shape::count_flipped_faces(T, V, F));
  expect_clean_repair(r, V, out, F, T);
  // Local and bounded: a few vertices around the fold, none moved farther than the vertex was pushed.
  EXPECT_LT(r.moved_vertices, 20);
  EXPECT_LE(r.max_displacement, push);
  // Deterministic: the same input gives the same output, bit for bit.
  Eigen::MatrixXd again;
  const auto s = shape::untangle(V, F, T, none, {}, again);
  EXPECT_EQ(again, out);
  EXPECT_EQ(s.rounds, r.rounds);
}

TEST(Untangle, RepairsASelfIntersectionWithABoundedMove) {
  Eigen::MatrixXd T, out;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi mirror = shape::mirror_map(T, F).vertex;
  // A wing: the template squashed to 5 % of its height, and the vertex at its top (with its mirror image)
  // pushed through its bottom sheet. The pit's walls still face up (no face flipped), but they cross the
  // bottom sheet.
  Eigen::MatrixXd V = T;
  V.col(1) *= 0.05;
  Eigen::Index top = 0;
  V.col(1).maxCoeff(&top);
  const double thick = V(top, 1) - V.col(1).minCoeff();
  V(top, 1) -= 1.3 * thick;
  V(mirror[top], 1) = V(top, 1);
  ASSERT_GT(shape::count_self_intersections(V, F), 0);
  ASSERT_EQ(shape::count_flipped_faces(T, V, F), 0);
  const auto r = shape::untangle(V, F, T, mirror, {}, out);
  EXPECT_GT(r.self_intersections_before, 0);
  EXPECT_EQ(r.flipped_before, 0);
  expect_clean_repair(r, V, out, F, T);
  EXPECT_LT(r.moved_vertices, 40);
  EXPECT_LE(r.max_displacement, 1.3 * thick);
  expect_mirror_symmetric(out, mirror);  // a symmetric mesh stays exactly symmetric
  Eigen::MatrixXd again;
  shape::untangle(V, F, T, mirror, {}, again);
  EXPECT_EQ(again, out);
}

TEST(Untangle, RemovesAPushedThroughVertexAndKeepsTheMirror) {
  Eigen::MatrixXd T, out;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi mirror = shape::mirror_map(T, F).vertex;
  const Eigen::VectorXi none;
  // One vertex (off the mirror plane) and its mirror image pushed through the sphere's centre: their faces
  // turn over and cross the far side.
  int k = 0;
  while (mirror[k] == k || std::abs(T(k, 0)) < 0.2) ++k;
  Eigen::MatrixXd V = T;
  V.row(k) *= -0.9;
  V.row(mirror[k]) = V.row(k);
  V(mirror[k], 0) = -V(k, 0);
  ASSERT_GT(shape::count_self_intersections(V, F), 0);
  ASSERT_GT(shape::count_flipped_faces(T, V, F), 0);
  const auto r = shape::untangle(V, F, T, mirror, {}, out);
  EXPECT_GT(r.self_intersections_before, 0);
  EXPECT_GT(r.flipped_before, 0);
  expect_clean_repair(r, V, out, F, T);
  // Only vertices near the defect moved, and the mesh is still exactly mirror-symmetric.
  expect_mirror_symmetric(out, mirror);
  EXPECT_GT(r.moved_vertices, 2);
  EXPECT_LT(r.moved_vertices, T.rows() / 4);
  EXPECT_NE(shape::describe_repair(r).find("vertices moved"), std::string::npos);
  EXPECT_EQ(shape::untangle_warning(r), "");
  // Stopped early: the log says loudly what is left.
  shape::UntangleOptions one;
  one.rounds = 1;
  const auto left = shape::untangle(V, F, T, mirror, one, out);
  ASSERT_FALSE(left.clean());
  const std::string warning = shape::untangle_warning(left);
  EXPECT_NE(warning.find("NOT clean"), std::string::npos) << warning;
  EXPECT_NE(warning.find(std::to_string(left.flipped) + " flipped faces"), std::string::npos) << warning;
  EXPECT_THROW(shape::untangle(V.topRows(10), F, T, none, {}, out), shape::Error);
  EXPECT_THROW(shape::untangle(V, F, T, mirror.head(5), {}, out), shape::Error);
  shape::UntangleOptions o;
  o.step = 0;
  EXPECT_THROW(shape::untangle(V, F, T, none, o, out), shape::Error);
  o = {};
  o.barrier_margin = 1;
  EXPECT_THROW(shape::untangle(V, F, T, none, o, out), shape::Error);
  o = {};
  o.min_step = 0;
  EXPECT_THROW(shape::untangle(V, F, T, none, o, out), shape::Error);
  o = {};
  o.barrier_steps = -1;
  EXPECT_THROW(shape::untangle(V, F, T, none, o, out), shape::Error);
}

TEST(ShrinkWrap, MovesASphereOntoABox) {
  Eigen::MatrixXd B, T, W;
  Eigen::MatrixXi BF, TF;
  box({0.3, 0.2, 0.4}, B, BF);
  shape::make_spherified_cube(4, T, TF);
  T *= 0.8 / T.row(0).norm();
  const shape::ClosestPointTree tree(B, BF);
  shape::shrink_wrap(T, TF, tree, {0, 0.5, 0.5}, W);
  EXPECT_EQ(W, T);  // no round: the start
  shape::shrink_wrap(T, TF, tree, {}, W);
  const double before = shape::point_mesh_distances(T, B, BF).mean();
  const double after = shape::point_mesh_distances(W, B, BF).mean();
  EXPECT_LT(after, 0.05 * before) << before << " → " << after;
  EXPECT_THROW(shape::shrink_wrap(T, TF, tree, {10, 0.0, 0.5}, W), shape::Error);
  EXPECT_THROW(shape::shrink_wrap(T, TF, tree, {10, 0.5, 1.5}, W), shape::Error);
  EXPECT_THROW(shape::shrink_wrap(T.topRows(5), TF, tree, {}, W), shape::Error);
}

TEST(CameraAngles, ReadsSoftRasCamerasInEitherOrder) {
  shape::test::TempDir dir("cameras");
  shape::write_npy(dir / "c.npy", shape::make_npy_float64({2, 3}, {2.5, 30, 45, 3.0, -10, 90}));
  const auto a = shape::read_camera_angles(dir / "c.npy");
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[1], Eigen::Vector3d(3.0, -10, 90));
  const auto cams = shape::cameras_from_angles(a, 15.0);
  const shape::Camera ref = shape::look_at_camera(2.5, 30, 45, 15.0);
  EXPECT_EQ(cams[0].eye, ref.eye);
  EXPECT_EQ(cams[0].R, ref.R);
  shape::write_npy(dir / "bad.npy", shape::make_npy_float64({3, 2}, {1, 2, 3, 4, 5, 6}));
  EXPECT_THROW(shape::read_camera_angles(dir / "bad.npy"), shape::Error);
  shape::write_npy(dir / "neg.npy", shape::make_npy_float64({1, 3}, {-1, 0, 0}));
  EXPECT_THROW(shape::read_camera_angles(dir / "neg.npy"), shape::Error);
  SHAPEKIT_REQUIRE_SHARED();
  // SoftRas's file is Fortran-ordered: rows must come out as (distance, elevation, azimuth).
  const auto softras =
      shape::read_camera_angles(shape::test::shared_dir() / "reference" / "softras" / "camera.npy");
  ASSERT_EQ(softras.size(), 120u);
  EXPECT_EQ(softras[0], Eigen::Vector3d(2.732, -60, 0));
  EXPECT_EQ(softras[1], Eigen::Vector3d(2.732, -60, -15));
}

TEST(DeformCli, ConvertsGoodCarsAndListsBadOnes) {
  SHAPEKIT_REQUIRE_SHARED();
  shape::test::TempDir dir("deform");
  {
    std::ofstream(dir / "nan.json")
        << R"({"car_type": "2x", "vertices": [[0,0,0],[1,0,0],[0,1,NaN]], "faces": [[1,2,3]]})";
    std::ofstream(dir / "flat.json")
        << R"({"car_type": "2x", "vertices": [[0,0,0],[1,0,0],[2,0,0]], "faces": [[1,2,3]]})";
  }
  const auto car = (shape::test::apollo_dir() / "car_models_json" / "aodi-a6.json").string();
  const auto res = shape::test::run_cli("deform --cad " + car + " '" + (dir / "nan.json").string() + "' '" +
                                        (dir / "flat.json").string() + "' --out '" + (dir / "out").string() +
                                        "' --iters 40 --views 8 --res 32");
  EXPECT_EQ(res.status, 1) << res.output;
  EXPECT_NE(res.output.find("failed"), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("flat.json"), std::string::npos) << res.output;
  EXPECT_NE(res.output.find("nan.json"), std::string::npos) << res.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "aodi-a6.obj"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "aodi-a6.json"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "flat.obj"));
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::read_mesh(dir / "out" / "aodi-a6.obj", V, F);
  EXPECT_EQ(V.rows(), 1352);
  EXPECT_EQ(F.rows(), 2700);
}

}  // namespace

TEST(LossPlateau, StopsOnAPlateauAndNotBefore) {
  // A loss falling as 1/(1 + k) plus a floor: windows of 10, gain threshold 1 %. The first k where the
  // criterion holds, computed independently from the closed form of the window sums.
  const int w = 10;
  const double gain = 0.01;
  std::vector<double> losses;
  const auto loss = [](int k) { return 0.05 + 1.0 / (1.0 + k); };
  int expected = -1;
  for (int n = 2 * w; n < 2000 && expected < 0; ++n) {
    double last = 0, before = 0;
    for (int k = n - w; k < n; ++k) last += loss(k);
    for (int k = n - 2 * w; k < n - w; ++k) before += loss(k);
    if (before - last < gain * before) expected = n;
  }
  ASSERT_GT(expected, 4 * w);  // a sequence that falls fast at first: the criterion is not trivially met
  int stopped = -1;
  for (int k = 0; k < 2000 && stopped < 0; ++k) {
    losses.push_back(loss(k));
    if (shape::loss_plateaued(losses, w, gain)) stopped = static_cast<int>(losses.size());
  }
  EXPECT_EQ(stopped, expected);
  // Flat from the start: as soon as two windows exist, not before; window 0 never stops.
  const std::vector<double> flat(2 * w, 0.3);
  EXPECT_TRUE(shape::loss_plateaued(flat, w, gain));
  EXPECT_FALSE(shape::loss_plateaued(std::vector<double>(2 * w - 1, 0.3), w, gain));
  EXPECT_FALSE(shape::loss_plateaued(flat, 0, gain));
  // Noise around a falling trend does not stop it while the windows' means fall by more than the gain.
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> noise(-0.05, 0.05);
  std::vector<double> noisy;
  for (int k = 0; k < 60; ++k) {
    noisy.push_back(1.0 - 0.01 * k + noise(rng));
    EXPECT_FALSE(shape::loss_plateaued(noisy, 20, gain)) << k;
  }
  EXPECT_THROW(shape::loss_plateaued(flat, -1, gain), shape::Error);
  EXPECT_THROW(shape::loss_plateaued(flat, w, std::nan("")), shape::Error);
}

TEST(DeformToTemplate, EarlyStoppingEndsStagesOnAPlateau) {
  Eigen::MatrixXd B, T;
  Eigen::MatrixXi BF, TF;
  box({0.9, 0.6, 2.0}, B, BF);
  shape::load_template("", T, TF);
  auto o = short_options();
  o.stages = {{32, 1e-4, 30}, {32, 1e-4, 300}};
  o.views = 8;
  o.views_per_iteration = 4;
  o.stage_end_lr = 1;  // a constant lr: the loss levels off and jitters
  o.surface_views = 24;
  o.surface_resolution = 128;
  o.repeat_below_iou = 0;
  o.plateau_window = 0;
  EXPECT_EQ(shape::deform_to_template(B, BF, T, TF, o).stage_steps, (std::vector<int>{30, 300}));
  o.plateau_window = 10;
  o.plateau_min_gain = 0.01;
  const auto early = shape::deform_to_template(B, BF, T, TF, o);
  ASSERT_EQ(early.stage_steps.size(), 2u);
  // The first stage falls fast for 30 steps and runs them all; the second starts where it ended and stops
  // early, though not before two windows.
  EXPECT_EQ(early.stage_steps[0], 30);
  EXPECT_LT(early.stage_steps[1], 150);
  EXPECT_GE(early.stage_steps[1], 20);
  EXPECT_EQ(early.iterations, early.stage_steps[0] + early.stage_steps[1]);
  EXPECT_GT(early.train_iou, 0.8);
  o.plateau_window = -1;
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, o), shape::Error);
  o.plateau_window = 10;
  o.plateau_min_gain = -0.1;
  EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, o), shape::Error);
}

// Query interval 2: the second call keeps the first call's nearest points as fixed correspondences (its
// value and gradient those of ρ(|x − p|) with p fixed), the third queries again (the full term's value).
TEST(SurfaceAttraction, QueryIntervalKeepsTheNearestPointsBetweenQueries) {
  Eigen::MatrixXd T, X;
  Eigen::MatrixXi TF, XF;
  shape::make_spherified_cube(4, T, TF);
  shape::make_spherified_cube(3, X, XF);
  X *= 1.3;
  const double eps = 0.05;
  shape::SurfaceAttraction every(T, TF, {}, eps), second(T, TF, {}, eps);
  second.set_query_interval(2);
  const shape::ClosestPointTree tree(T, TF);
  Eigen::MatrixXd P(X.rows(), 3);
  for (int i = 0; i < X.rows(); ++i) P.row(i) = tree.closest_point(X.row(i).transpose()).transpose();
  EXPECT_NEAR(second.accumulate(X), every.accumulate(X), 1e-14);
  Eigen::MatrixXd Y = X;
  Y.col(0).array() += 0.2;  // the nearest points move: a fixed correspondence differs from the full term
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(Y.rows(), 3), want = g;
  double fixed = 0;
  for (int i = 0; i < Y.rows(); ++i) {
    const Eigen::RowVector3d d = Y.row(i) - P.row(i);
    const double r = std::sqrt(d.squaredNorm() + eps * eps);
    fixed += (r - eps) / static_cast<double>(Y.rows());
    want.row(i) = d / (r * static_cast<double>(Y.rows()));
  }
  EXPECT_NEAR(second.accumulate(Y, 1.0, &g), fixed, 1e-14);
  EXPECT_LT((g - want).norm(), 1e-12 * want.norm());
  const double full = every.accumulate(Y);
  EXPECT_GT(std::abs(full - fixed), 1e-3);
  EXPECT_NEAR(second.accumulate(Y), full, 1e-14);  // the third call queries
  EXPECT_THROW(second.set_query_interval(0), shape::Error);
}

// ½‖X − target‖², the objective of the clean-descent tests.
shape::ObjectiveGradient towards(const Eigen::MatrixXd& target) {
  return [target](const Eigen::MatrixXd& X, Eigen::MatrixXd& G) {
    G = X - target;
    return 0.5 * G.squaredNorm();
  };
}

TEST(CleanDescent, IsAdamWhereNothingFoldsOrCrosses) {
  Eigen::MatrixXd T, V;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::MatrixXd target = 1.2 * T;  // growing a sphere folds nothing
  shape::CleanDescentOptions o;
  o.steps = 30;
  o.lr = 1e-3;
  const auto r = shape::clean_descent(T, F, T, {}, o, towards(target), V);
  // The reference: the same Adam steps with no check at all.
  Eigen::MatrixXd X = T, G;
  shape::Adam adam(o.beta1, o.beta2);
  for (int it = 0; it < o.steps; ++it) {
    towards(target)(X, G);
    adam.step(X, G, o.lr);
  }
  EXPECT_EQ(V, X);
  EXPECT_EQ(r.steps, 30);
  EXPECT_EQ(r.undone, 0);
  EXPECT_EQ(r.loss_before, 0.5 * (T - target).squaredNorm());
  EXPECT_EQ(r.loss_after, 0.5 * (X - target).squaredNorm());
  EXPECT_LT(r.loss_after, r.loss_before);
  shape::CleanDescentOptions none = o;
  none.steps = 0;
  V.setConstant(T.rows(), 3, 7.0);  // overwritten
  EXPECT_EQ(shape::clean_descent(T, F, T, {}, none, towards(target), V).steps, 0);
  EXPECT_EQ(V, T);
}

TEST(CleanDescent, NeverLeavesAFlippedFaceOrACrossing) {
  Eigen::MatrixXd T, V;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi mirror = shape::mirror_map(T, F).vertex;
  // Pulling the sphere's top half down through its bottom: unchecked, the descent turns faces over and
  // crosses the sheets.
  Eigen::MatrixXd target = T;
  for (Eigen::Index v = 0; v < T.rows(); ++v)
    if (T(v, 1) > 0) target(v, 1) = -1.5 * T(v, 1);
  shape::CleanDescentOptions o;
  o.steps = 60;
  o.lr = 0.02;
  Eigen::MatrixXd X = T, G;
  shape::Adam adam(o.beta1, o.beta2);
  for (int it = 0; it < o.steps; ++it) {
    towards(target)(X, G);
    adam.step(X, G, o.lr);
  }
  ASSERT_GT(shape::count_flipped_faces(T, X, F) + shape::count_self_intersections(X, F), 0);
  const auto r = shape::clean_descent(T, F, T, mirror, o, towards(target), V);
  EXPECT_EQ(shape::count_flipped_faces(T, V, F), 0);
  EXPECT_EQ(shape::count_self_intersections(V, F), 0);
  EXPECT_EQ(r.steps, 60);
  EXPECT_GT(r.undone, 0);
  EXPECT_LT(r.loss_after, 0.8 * r.loss_before);  // it still went far down
  expect_mirror_symmetric(V, mirror);            // the target is symmetric, and so is every step
  Eigen::MatrixXd again;
  shape::clean_descent(T, F, T, mirror, o, towards(target), again);
  EXPECT_EQ(again, V);  // deterministic
}

TEST(CleanDescent, RefusesAnUncleanStartAndBadOptionsAndStopsWhereTheObjectiveIsNotFinite) {
  Eigen::MatrixXd T, V;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  shape::CleanDescentOptions o;
  o.steps = 10;
  const auto zero = towards(T);
  Eigen::MatrixXd flipped = T;
  flipped.col(0) *= -1;  // every face turned over
  EXPECT_THROW(shape::clean_descent(flipped, F, T, {}, o, zero, V), shape::Error);
  const std::vector<std::function<void(shape::CleanDescentOptions&)>> breakers = {
      [](shape::CleanDescentOptions& b) { b.steps = -1; }, [](shape::CleanDescentOptions& b) { b.lr = 0; },
      [](shape::CleanDescentOptions& b) { b.lr = std::nan(""); },
      [](shape::CleanDescentOptions& b) { b.beta1 = 1; }};
  for (const auto& bad : breakers) {
    auto b = o;
    bad(b);
    EXPECT_THROW(shape::clean_descent(T, F, T, {}, b, zero, V), shape::Error);
  }
  EXPECT_THROW(shape::clean_descent(T, F, T, Eigen::VectorXi::Zero(3), o, zero, V), shape::Error);
  EXPECT_THROW(shape::clean_descent(T.topRows(10), F, T, {}, o, zero, V), shape::Error);
  // The fourth evaluation is not finite: three steps taken, the mesh of the third kept.
  int calls = 0;
  const Eigen::MatrixXd target = 1.2 * T;
  const shape::ObjectiveGradient failing = [&](const Eigen::MatrixXd& X, Eigen::MatrixXd& G) {
    const double loss = towards(target)(X, G);
    return ++calls == 4 ? std::nan("") : loss;
  };
  const auto r = shape::clean_descent(T, F, T, {}, o, failing, V);
  EXPECT_EQ(r.steps, 3);
  o.steps = 3;
  Eigen::MatrixXd W;
  shape::clean_descent(T, F, T, {}, o, towards(target), W);
  EXPECT_EQ(V, W);
}

TEST(DefectRegion, GrowsByRingsAndClosesUnderTheMirror) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi mirror = shape::mirror_map(T, F).vertex;
  const auto nbr = shape::edge_neighbours(F, T.rows());
  for (const auto& around : nbr) EXPECT_GE(around.size(), 3u);  // a closed mesh: every vertex has a fan
  int f = 0;
  while (mirror[F(f, 0)] == F(f, 0) || mirror[F(f, 1)] == F(f, 1) || mirror[F(f, 2)] == F(f, 2) ||
         T(F(f, 0), 0) < 0.3)
    ++f;  // a face well off the mirror plane
  std::vector<int> own = {F(f, 0), F(f, 1), F(f, 2)};
  std::sort(own.begin(), own.end());
  EXPECT_EQ(shape::defect_region(F, {f}, nbr, 0, {}), own);
  // One ring: the face's vertices and every neighbour of theirs, nothing else.
  std::set<int> ring(own.begin(), own.end());
  for (int v : own) ring.insert(nbr[v].begin(), nbr[v].end());
  const std::vector<int> one = shape::defect_region(F, {f}, nbr, 1, {});
  EXPECT_EQ(std::set<int>(one.begin(), one.end()), ring);
  EXPECT_TRUE(std::is_sorted(one.begin(), one.end()));
  // With the mirror map: the set and its mirror image, twice the size for a face off the plane.
  const std::vector<int> both = shape::defect_region(F, {f}, nbr, 1, mirror);
  EXPECT_EQ(both.size(), 2 * one.size());
  for (int v : both) EXPECT_TRUE(std::binary_search(both.begin(), both.end(), mirror[v])) << v;
  EXPECT_TRUE(shape::defect_region(F, {}, nbr, 3, mirror).empty());
}

// The local repair's objective in the tests: the orientation barrier at 0.1 · 10^round, and a pull back
// to `anchor` so that moving is not free.
shape::RoundObjective barrier_and_anchor(const Eigen::MatrixXd& T, const Eigen::MatrixXi& F,
                                         const Eigen::MatrixXd& anchor) {
  return [T, F, anchor](const Eigen::MatrixXd& X, int round, Eigen::MatrixXd& G) {
    const shape::OrientationBarrier barrier(T, F, 0.1, 1e-6);
    G = X - anchor;
    return 0.5 * G.squaredNorm() + barrier.accumulate(X, 0.1 * std::pow(10.0, round), &G);
  };
}

TEST(LocalRepair, TurnsAVertexPushedPastItsNeighbourBackMovingOnlyItsRegion) {
  Eigen::MatrixXd T, V;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi mirror = shape::mirror_map(T, F).vertex;
  int k = 0;
  while (mirror[k] == k || std::abs(T(k, 0)) < 0.2) ++k;
  // A vertex and its mirror image pushed sideways past a neighbour: the faces between turn over.
  const int w = shape::edge_neighbours(F, T.rows())[k][0];
  Eigen::MatrixXd V0 = T;
  V0.row(k) = T.row(k) + 1.5 * (T.row(w) - T.row(k));
  V0.row(mirror[k]) << -V0(k, 0), V0(k, 1), V0(k, 2);
  const int flipped = shape::count_flipped_faces(T, V0, F);
  ASSERT_GT(flipped, 0);
  shape::LocalRepairOptions o;
  o.rings = 2;
  o.lr = 0.005;
  const auto r = shape::local_orientation_repair(V0, F, T, mirror, o, barrier_and_anchor(T, F, V0), V);
  EXPECT_EQ(r.flipped_before, flipped);
  EXPECT_EQ(r.flipped, 0);
  EXPECT_EQ(r.self_intersections, 0);
  EXPECT_EQ(shape::count_flipped_faces(T, V, F), 0);
  EXPECT_GE(r.rounds, 1);
  EXPECT_EQ(r.steps, r.rounds * o.steps);
  expect_mirror_symmetric(V, mirror);
  // Only the vertices within the rings of the defective faces moved (they are all around k and its image).
  std::vector<int> faces;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) == k || F(f, c) == mirror[k]) faces.push_back(static_cast<int>(f));
  const std::vector<int> allowed =
      shape::defect_region(F, faces, shape::edge_neighbours(F, T.rows()), o.rings + 1, mirror);
  int moved = 0;
  for (Eigen::Index v = 0; v < T.rows(); ++v)
    if (V.row(v) != V0.row(v)) {
      ++moved;
      EXPECT_TRUE(std::binary_search(allowed.begin(), allowed.end(), static_cast<int>(v))) << v;
    }
  EXPECT_EQ(r.moved_vertices, moved);
  EXPECT_GT(moved, 2);
  EXPECT_NEAR(r.max_displacement, (V - V0).rowwise().norm().maxCoeff(), 1e-15);
  EXPECT_NE(shape::describe_repair(r).find("local repair"), std::string::npos);
  Eigen::MatrixXd again;
  shape::local_orientation_repair(V0, F, T, mirror, o, barrier_and_anchor(T, F, V0), again);
  EXPECT_EQ(again, V);  // deterministic
}

TEST(LocalRepair, LeavesACleanMeshBitForBitAndRefusesBadInput) {
  Eigen::MatrixXd T, V;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const shape::LocalRepairOptions o;
  const auto objective = barrier_and_anchor(T, F, T);
  V.setConstant(T.rows(), 3, 7.0);  // overwritten
  const auto r = shape::local_orientation_repair(T, F, T, {}, o, objective, V);
  EXPECT_EQ(V, T);
  EXPECT_EQ(r.rounds, 0);
  EXPECT_EQ(r.moved_vertices, 0);
  EXPECT_EQ(shape::describe_repair(r), "");
  const std::vector<std::function<void(shape::LocalRepairOptions&)>> breakers = {
      [](shape::LocalRepairOptions& b) { b.rounds = -1; },
      [](shape::LocalRepairOptions& b) { b.steps = 0; },
      [](shape::LocalRepairOptions& b) { b.rings = -1; },
      [](shape::LocalRepairOptions& b) { b.lr = 0; },
      [](shape::LocalRepairOptions& b) { b.lr = std::nan(""); },
      [](shape::LocalRepairOptions& b) { b.beta2 = 1; }};
  for (const auto& bad : breakers) {
    auto b = o;
    bad(b);
    EXPECT_THROW(shape::local_orientation_repair(T, F, T, {}, b, objective, V), shape::Error);
  }
  EXPECT_THROW(shape::local_orientation_repair(T.topRows(10), F, T, {}, o, objective, V), shape::Error);
  EXPECT_THROW(shape::local_orientation_repair(T, F, T, Eigen::VectorXi::Zero(3), o, objective, V),
               shape::Error);
  // A defect to repair and an objective that turns non-finite: refused with a message, not a NaN mesh.
  Eigen::MatrixXd flipped = T;
  flipped.col(0) *= -1;
  const shape::RoundObjective failing = [](const Eigen::MatrixXd& X, int, Eigen::MatrixXd& G) {
    G = Eigen::MatrixXd::Zero(X.rows(), 3);
    return std::nan("");
  };
  EXPECT_THROW(shape::local_orientation_repair(flipped, F, T, {}, o, failing, V), shape::Error);
}
