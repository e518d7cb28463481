// The completeness term (deform/surface_completeness.h) and its point-triangle kernel
// (mesh/closest_point_triangle.h): the kernel against CGAL, the term's gradient against finite differences,
// its correspondences against a brute-force nearest point, the mirror halves against the full term, and a
// conversion that it brings closer to a CAD surface the one-sided term leaves uncovered.
#include <array>
#include <cmath>
#include <fstream>
#include <iostream>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/deform/deform_objective.h"
#include "libshape/deform/deform_to_template.h"
#include "libshape/deform/surface_completeness.h"
#include "libshape/eval/point_mesh_distance.h"
#include "libshape/io/write_mesh.h"
#include "libshape/mesh/closest_point_tree.h"
#include "libshape/mesh/closest_point_triangle.h"
#include "libshape/mesh/mesh_info.h"
#include "libshape/mesh/sample_surface.h"
#include "libshape/render/camera.h"
#include "libshape/template/load_template.h"
#include "libshape/template/mirror_map.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

namespace {

Eigen::Vector3d point_at(const Eigen::Vector3d& b, const Eigen::Vector3d& a, const Eigen::Vector3d& p,
                         const Eigen::Vector3d& c) {
  return b[0] * a + b[1] * p + b[2] * c;
}

// Random points around a sphere of radius 1.25 (inside and outside the unit one), fixed seed.
Eigen::MatrixXd shell_points(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> r(1.05, 1.45);
  Eigen::MatrixXd P(n, 3);
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    P.row(i) = (r(rng) * d.normalized()).transpose();
  }
  return P;
}

using shape::test::box;

TEST(DeformObjective, CompletenessTermEntersValueAndGradient) {
  Eigen::MatrixXd B, T;
  Eigen::MatrixXi BF, TF;
  box({0.25, 0.15, 0.35}, B, BF);
  shape::make_spherified_cube(2, T, TF);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(0.45, 0.55);
  for (int i = 0; i < T.rows(); ++i) T.row(i) *= jitter(rng) / T.row(i).norm();
  const Eigen::MatrixXd samples = shape::sample_surface(B, BF, 200, 3).points;
  shape::DeformObjectiveWeights w{0.05, 0.01, 0.0, 0.01, 0.0, 0.1};
  w.completeness = 0.7;
  const auto cams = shape::sphere_cameras(3, 2.732, 15.0);
  shape::DeformObjective obj(B, BF, T, TF, cams, w, {}, samples);
  obj.set_stage(32, 2e-3, 1e-4, shape::SoftRasterPath::Scalar);
  const std::vector<int> views = {2, 0, 1};
  Eigen::MatrixXd g, scratch;
  const shape::DeformLoss L = obj.evaluate(T, views, g);
  EXPECT_GT(L.completeness, 0.05);
  EXPECT_NEAR(L.total,
              L.iou + w.laplacian * L.laplacian + w.flatten * L.flatten + w.completeness * L.completeness,
              1e-15);
  const Eigen::MatrixXd fd = shape::test::central_differences(
      T, [&](const Eigen::MatrixXd& X) { return obj.evaluate(X, views, scratch).total; });
  EXPECT_LT((g - fd).norm() / fd.norm(), 1e-3);
  // Weight 0: the term is not evaluated and the objective is the one without samples.
  obj.set_completeness_weight(0);
  auto none = w;
  none.completeness = 0;
  shape::DeformObjective plain(B, BF, T, TF, cams, none, {});
  plain.set_stage(32, 2e-3, 1e-4, shape::SoftRasterPath::Scalar);
  Eigen::MatrixXd g0;
  EXPECT_EQ(obj.evaluate(T, views, g).total, plain.evaluate(T, views, g0).total);
  EXPECT_EQ(g, g0);
  EXPECT_THROW(plain.set_completeness_weight(0.1), shape::Error);  // no samples
  EXPECT_THROW(obj.set_completeness_weight(-1), shape::Error);
  EXPECT_THROW(obj.set_completeness_query_interval(0), shape::Error);
  EXPECT_THROW(shape::DeformObjective(B, BF, T, TF, cams, w, {}), shape::Error);  // weighted, no samples
}

// A box with a narrow slot cut across its top, 0.3 deep: every silhouette is the box's, and the one-sided
// 3D term pulls only the few vertices above the slot into it; the slot's walls and floor stay far from
// the mesh (completeness) until the CAD's own samples pull the mesh in.
TEST(DeformToTemplate, CompletenessTermBringsTheMeshCloserToTheCad) {
  Eigen::MatrixXd V(16, 3);
  V << -2, -1, -1, 2, -1, -1, 2, -1, 1, -2, -1, 1,                 // bottom corners
      -2, 1, -1, 2, 1, -1, 2, 1, 1, -2, 1, 1,                      // top corners
      -2, 1, -0.25, 2, 1, -0.25, 2, 1, 0.25, -2, 1, 0.25,          // the slot's rim
      -2, 0.4, -0.25, 2, 0.4, -0.25, 2, 0.4, 0.25, -2, 0.4, 0.25;  // its floor
  std::vector<Eigen::Vector3i> tris;
  const auto quad = [&](int a, int b, int c, int d) { tris.push_back({a, b, c}), tris.push_back({a, c, d}); };
  quad(0, 1, 2, 3), quad(0, 1, 5, 4), quad(2, 3, 7, 6);            // bottom, the two long sides
  quad(4, 5, 9, 8), quad(11, 10, 6, 7);                            // top, either side of the slot
  quad(8, 9, 13, 12), quad(10, 11, 15, 14), quad(12, 13, 14, 15);  // slot walls and floor
  // the two ends, each a pentagon-with-notch as triangles
  for (const auto& e : {std::array<int, 6>{0, 3, 7, 11, 15, 12}, std::array<int, 6>{1, 2, 6, 10, 14, 13}}) {
    tris.push_back({e[0], e[1], e[5]}), tris.push_back({e[1], e[4], e[5]}),
        tris.push_back({e[1], e[2], e[4]});
    tris.push_back({e[2], e[3], e[4]});
    tris.push_back({e[0], e[5], e[0] == 0 ? 8 : 9}),
        tris.push_back({e[0], e[0] == 0 ? 8 : 9, e[0] == 0 ? 4 : 5});
  }
  Eigen::MatrixXi F(static_cast<int>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i) F.row(static_cast<int>(i)) = tris[i].transpose();
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  shape::DeformOptions o;
  o.views = 16;
  o.stages = {{32, 1e-4, 80}, {64, 2.5e-5, 70}};
  o.thin_stages.clear();  // a short test schedule: no 256²/512² thin stages
  o.surface_views = 24;   // the outer surface of a box needs few views
  o.surface_resolution = 256;
  const Eigen::MatrixXd cad_samples = shape::sample_surface(V, F, 4000, 9).points;
  double completeness[2];
  for (int with = 0; with < 2; ++with) {
    o.completeness_weight = with ? 1.0 : 0.0;
    const auto r = shape::deform_to_template(V, F, T, TF, o);
    EXPECT_TRUE(shape::mesh_info(r.V, r.F).closed);
    completeness[with] = shape::point_mesh_distances(cad_samples, r.V, r.F).mean();
  }
  std::cout << "CAD → mesh mean distance without / with the term: " << completeness[0] << " / "
            << completeness[1] << "\n";
  EXPECT_LT(completeness[1], 0.7 * completeness[0]);
}

TEST(ClosestPointTriangle, MatchesCgalOnRandomAndThinTriangles) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  int thin = 0;
  for (int t = 0; t < 3000; ++t) {
    Eigen::Vector3d a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng)), c(u(rng), u(rng), u(rng));
    if (t % 3 == 1) c = a + (b - a) * 0.5 + 1e-4 * Eigen::Vector3d(u(rng), u(rng), u(rng)), ++thin;  // sliver
    const Eigen::Vector3d p = 2.0 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d bary = shape::closest_point_triangle(p, a, b, c);
    EXPECT_NEAR(bary.sum(), 1.0, 1e-12);
    EXPECT_GE(bary.minCoeff(), 0.0);
    Eigen::MatrixXd V(3, 3);
    V << a.transpose(), b.transpose(), c.transpose();
    const Eigen::MatrixXi F = (Eigen::MatrixXi(1, 3) << 0, 1, 2).finished();
    const shape::ClosestPointTree tree(V, F);
    const Eigen::Vector3d want = tree.closest_point(p);
    EXPECT_LT((point_at(bary, a, b, c) - want).norm(), 1e-9) << "triangle " << t;
  }
  EXPECT_EQ(thin, 1000);
  // Degenerate: collinear and coincident corners (no face for CGAL), the nearest point of the segment.
  const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(1, 0, 0), p(1.5, 1, 0);
  EXPECT_LT(
      (point_at(shape::closest_point_triangle(p, a, b, c), a, b, c) - Eigen::Vector3d(1.5, 0, 0)).norm(),
      1e-12);
  EXPECT_LT((point_at(shape::closest_point_triangle(p, a, a, a), a, a, a) - a).norm(), 1e-12);
}

TEST(SurfaceCompleteness, GradientMatchesFiniteDifferences) {
  Eigen::MatrixXd X;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(3, X, F);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> scale(0.95, 1.15);
  for (int i = 0; i < X.rows(); ++i) X.row(i) *= scale(rng);
  const Eigen::MatrixXd P = shell_points(300, 11);
  const double eps = 0.05;
  for (const int interval : {1, 1000}) {  // correspondences re-queried at every call, and fixed
    shape::SurfaceCompleteness term(P, F, static_cast<int>(X.rows()), eps);
    term.set_query_interval(interval);
    Eigen::MatrixXd g = Eigen::MatrixXd::Zero(X.rows(), 3);
    EXPECT_GT(term.accumulate(X, 2.0, &g), 0.0);
    const Eigen::MatrixXd fd = shape::test::central_differences(
        X, [&](const Eigen::MatrixXd& Y) { return 2.0 * term.accumulate(Y); });
    EXPECT_LT((g - fd).norm() / fd.norm(), 1e-6) << "interval " << interval;
  }
  // Samples on the mesh cost nothing and pull nothing.
  const shape::SurfaceSamples on = shape::sample_surface(X, F, 200, 5);
  shape::SurfaceCompleteness at(on.points, F, static_cast<int>(X.rows()), eps);
  Eigen::MatrixXd g0 = Eigen::MatrixXd::Zero(X.rows(), 3);
  EXPECT_NEAR(at.accumulate(X, 1.0, &g0), 0.0, 1e-12);
  EXPECT_LT(g0.norm(), 1e-9);
}

// Samples inside the mesh weigh the inside weight, those outside 1: the weight is the one a brute-force
// point-in-convex-mesh test gives, the value is linear in it, and the gradient with it matches central
// differences with fixed and with re-queried correspondences.
TEST(SurfaceCompleteness, InsideWeightScalesTheSamplesInsideTheMesh) {
  Eigen::MatrixXd X;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(3, X, F);  // vertices on the unit sphere: a convex mesh, faces wound outwards
  std::mt19937 rng(23);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> r(0.5, 1.5);
  Eigen::MatrixXd P(400, 3);
  for (int i = 0; i < P.rows(); ++i) {
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    P.row(i) = (r(rng) * d.normalized()).transpose();
  }
  const int n = static_cast<int>(X.rows());
  int inside = 0;
  shape::SurfaceCompleteness term(P, F, n, 0.05);
  term.set_inside_weight(0.25);
  const double e = term.accumulate(X);
  for (int j = 0; j < P.rows(); ++j) {
    bool in = true;  // behind every face's plane
    for (int f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3d x0 = X.row(F(f, 0)), x1 = X.row(F(f, 1)), x2 = X.row(F(f, 2));
      in = in && (x1 - x0).cross(x2 - x0).dot(P.row(j).transpose() - x0) < 0;
    }
    inside += in;
    EXPECT_EQ(term.sample_weights()(j), in ? 0.25 : 1.0) << "sample " << j;
  }
  EXPECT_GT(inside, 50);
  EXPECT_LT(inside, 350);
  shape::SurfaceCompleteness all(P, F, n, 0.05), outside_only(P, F, n, 0.05);
  outside_only.set_inside_weight(0);
  const double e1 = all.accumulate(X), e0 = outside_only.accumulate(X);
  EXPECT_GT(e1 - e0, 0.01);
  EXPECT_NEAR(e, e0 + 0.25 * (e1 - e0), 1e-12);
  // Gradient, on a mesh no longer convex (the weight then follows each sample's nearest face).
  std::uniform_real_distribution<double> scale(0.95, 1.15);
  for (int i = 0; i < X.rows(); ++i) X.row(i) *= scale(rng);
  for (const int interval : {1, 1000}) {
    shape::SurfaceCompleteness t(P, F, n, 0.05);
    t.set_inside_weight(0.25);
    t.set_query_interval(interval);
    Eigen::MatrixXd grad = Eigen::MatrixXd::Zero(n, 3);
    EXPECT_GT(t.accumulate(X, 2.0, &grad), 0.0);
    const Eigen::MatrixXd fd =
        shape::test::central_differences(X, [&](const Eigen::MatrixXd& Y) { return 2.0 * t.accumulate(Y); });
    EXPECT_LT((grad - fd).norm() / fd.norm(), 1e-6) << "interval " << interval;
  }
  EXPECT_THROW(term.set_inside_weight(-0.1), shape::Error);
  EXPECT_THROW(term.set_inside_weight(NAN), shape::Error);
  EXPECT_THROW(term.set_inside_weight(INFINITY), shape::Error);
}

TEST(SurfaceCompleteness, CorrespondencesAreTheNearestPointsOnAnEvenMesh) {
  Eigen::MatrixXd X;
  Eigen::MatrixXi F;
  shape::load_template("", X, F);                      // the conversion's template
  X.col(0) *= 0.45, X.col(1) *= 0.3, X.col(2) *= 1.0;  // stretched to a car's proportions
  Eigen::MatrixXd P = shell_points(2000, 13);
  P.col(0) *= 0.45, P.col(1) *= 0.3;
  shape::SurfaceCompleteness term(P, F, static_cast<int>(X.rows()), 0.01);
  term.accumulate(X);
  const Eigen::VectorXd exact = shape::point_mesh_distances(P, X, F);
  int equal = 0;
  for (int j = 0; j < P.rows(); ++j) {
    const int f = term.faces()(j);
    ASSERT_GE(f, 0);
    const Eigen::Vector3d q = point_at(term.barycentric().row(j).transpose(), X.row(F(f, 0)).transpose(),
                                       X.row(F(f, 1)).transpose(), X.row(F(f, 2)).transpose());
    const double d = (q - P.row(j).transpose()).norm();
    double nearest_vertex = INFINITY;
    for (int i = 0; i < X.rows(); ++i)
      nearest_vertex = std::min(nearest_vertex, (X.row(i) - P.row(j)).norm());
    EXPECT_GE(d, exact(j) - 1e-12);
    EXPECT_LE(d, nearest_vertex + 1e-12);
    if (d <= exact(j) + 1e-9) ++equal;
  }
  EXPECT_GE(equal, 0.99 * P.rows()) << equal << " of " << P.rows();
}

TEST(SurfaceCompleteness, OneSideAtATimeGivesTheFullTermOnASymmetricTarget) {
  Eigen::MatrixXd X;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(4, X, F);
  const shape::MirrorMap m = shape::mirror_map(X, F);
  ASSERT_TRUE(m.symmetric());
  ASSERT_GE(m.face.minCoeff(), 0);  // faces mirror onto faces: nearest points mirror exactly
  // A random symmetric shape and a symmetric set of samples, none on the plane.
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> s(0.9, 1.2);
  for (int i = 0; i < X.rows(); ++i)
    if (m.vertex(i) >= i) {
      X.row(i) *= s(rng);
      X.row(m.vertex(i)) << -X(i, 0), X(i, 1), X(i, 2);
    }
  Eigen::MatrixXd half = shell_points(200, 19);
  half.col(0) = half.col(0).cwiseAbs().array() + 1e-3;
  Eigen::MatrixXd P(400, 3);
  P << half, half;
  P.bottomRows(200).col(0) *= -1;
  const int n = static_cast<int>(X.rows());
  shape::SurfaceCompleteness full(P, F, n, 0.05), sided(P, F, n, 0.05);
  sided.set_mirror(true);
  // The symmetrized gradient is what the symmetric parametrization's chain rule sees.
  const auto symmetrized = [&](const Eigen::MatrixXd& g) {
    Eigen::MatrixXd out(g.rows(), 3);
    for (int i = 0; i < g.rows(); ++i)
      out.row(i) = g.row(i) + Eigen::RowVector3d(-g(m.vertex(i), 0), g(m.vertex(i), 1), g(m.vertex(i), 2));
    return out;
  };
  Eigen::MatrixXd gf = Eigen::MatrixXd::Zero(n, 3);
  const double ef = full.accumulate(X, 1.0, &gf);
  for (int call = 0; call < 2; ++call) {  // both sides
    Eigen::MatrixXd gs = Eigen::MatrixXd::Zero(n, 3);
    EXPECT_NEAR(sided.accumulate(X, 1.0, &gs), ef, 1e-12 * ef) << "call " << call;
    EXPECT_LT((symmetrized(gs) - symmetrized(gf)).norm(), 1e-12 * gf.norm()) << "call " << call;
    int active = 0;
    for (int j = 0; j < P.rows(); ++j) active += sided.faces()(j) >= 0;
    EXPECT_EQ(active, 200);
    EXPECT_EQ(sided.faces()(call == 0 ? 0 : 200) >= 0, true);
  }
  // A lopsided target: the sides differ, so the test can fail.
  Eigen::MatrixXd Q = P;
  Q.topRows(200) *= 1.2;
  shape::SurfaceCompleteness lop(Q, F, n, 0.05);
  lop.set_mirror(true);
  EXPECT_GT(std::abs(lop.accumulate(X) - lop.accumulate(X)), 1e-3);
}

TEST(SurfaceCompleteness, RejectsBadInput) {
  Eigen::MatrixXd X;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(2, X, F);
  const int n = static_cast<int>(X.rows());
  const Eigen::MatrixXd P = shell_points(10, 1);
  EXPECT_THROW(shape::SurfaceCompleteness(Eigen::MatrixXd(0, 3), F, n, 0.1), shape::Error);
  Eigen::MatrixXd bad = P;
  bad(2, 1) = NAN;
  EXPECT_THROW(shape::SurfaceCompleteness(bad, F, n, 0.1), shape::Error);
  EXPECT_THROW(shape::SurfaceCompleteness(P, F, n, 0.0), shape::Error);
  EXPECT_THROW(shape::SurfaceCompleteness(P, F, n - 1, 0.1), shape::Error);  // an index ≥ n
  EXPECT_THROW(shape::SurfaceCompleteness(P, F, n + 1, 0.1), shape::Error);  // a vertex on no face
  EXPECT_THROW(shape::SurfaceCompleteness(P, Eigen::MatrixXi(0, 3), n, 0.1), shape::Error);
  shape::SurfaceCompleteness term(P, F, n, 0.1);
  EXPECT_THROW(term.set_query_interval(0), shape::Error);
  EXPECT_THROW(term.accumulate(Eigen::MatrixXd::Zero(n - 1, 3)), shape::Error);
  Eigen::MatrixXd wrong = Eigen::MatrixXd::Zero(2, 3);
  EXPECT_THROW(term.accumulate(X, 1.0, &wrong), shape::Error);
  Eigen::MatrixXd nan = X;
  nan(0, 0) = NAN;
  EXPECT_THROW(term.accumulate(nan), shape::Error);
}

TEST(DeformToTemplate, RejectsBadCompletenessOptions) {
  Eigen::MatrixXd B, T;
  Eigen::MatrixXi BF, TF;
  box({0.5, 0.3, 1.0}, B, BF);
  shape::load_template("", T, TF);
  shape::DeformOptions o;
  o.stages = {{16, 1e-3, 1}};
  o.thin_stages.clear();  // a short test schedule: no 256²/512² thin stages
  o.completeness_weight = -1;
  EXPECT_THROW(shape::validate_deform_options(o), shape::Error);
  o.completeness_weight = NAN;
  EXPECT_THROW(shape::validate_deform_options(o), shape::Error);
  o.completeness_weight = 1;
  for (int* field : {&o.completeness_samples, &o.completeness_stages, &o.completeness_query_interval}) {
    const int keep = *field;
    *field = 0;
    EXPECT_THROW(shape::deform_to_template(B, BF, T, TF, o), shape::Error);
    *field = keep;
  }
  for (const double w : {-0.5, double(NAN), double(INFINITY)}) {
    o.completeness_inside_weight = w;
    EXPECT_THROW(shape::validate_deform_options(o), shape::Error);
  }
  o.completeness_inside_weight = 0.5;
  o.completeness_weight = 0;  // off: its other fields are not used
  o.completeness_samples = 0;
  EXPECT_NO_THROW(shape::validate_deform_options(o));
}

// The CLI's flags reach the options and the conversion record; more stages than the schedule has turn the
// term on throughout.
TEST(DeformCli, CompletenessFlagsAreRecorded) {
  shape::test::TempDir dir("completeness");
  Eigen::MatrixXd B;
  Eigen::MatrixXi BF;
  box({0.5, 0.3, 1.0}, B, BF);
  shape::write_obj(dir / "box.obj", B, BF);
  const auto run = shape::test::run_cli(
      "deform --cad '" + (dir / "box.obj").string() +
      "' --schedule 16:1e-3:4 --views 8 --threads 1 --surface-views 8 --surface-res 64 --completeness-weight "
      "0.5 "
      "--completeness-samples 300 --completeness-stages 3 --completeness-query-interval 2 "
      "--completeness-inside-weight 0.75 --out '" +
      (dir / "out").string() + "'");
  ASSERT_EQ(run.status, 0) << run.output;
  std::ifstream in(dir / "out" / "box.json");
  const nlohmann::json p = nlohmann::json::parse(in)["parameters"];
  EXPECT_EQ(p["completeness_weight"], 0.5);
  EXPECT_EQ(p["completeness_samples"], 300);
  EXPECT_EQ(p["completeness_stages"], 3);
  EXPECT_EQ(p["completeness_query_interval"], 2);
  EXPECT_EQ(p["completeness_inside_weight"], 0.75);
  const auto bad = shape::test::run_cli("deform --cad '" + (dir / "box.obj").string() +
                                        "' --completeness-stages 0 --out '" + (dir / "bad").string() + "'");
  EXPECT_NE(bad.status, 0);
}

}  // namespace
