// Evaluation (libshape/eval): mesh quality checks, sampling, silhouette IoU, outer-surface distances, the
// set evaluation and `shapekit eval`.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/eval/eval_json.h"
#include "libshape/eval/evaluate_conversion.h"
#include "libshape/eval/evaluate_set.h"
#include "libshape/eval/match_meshes.h"
#include "libshape/eval/mesh_quality.h"
#include "libshape/eval/point_mesh_distance.h"
#include "libshape/eval/view_iou.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/mesh/closest_point_tree.h"
#include "libshape/mesh/sample_surface.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

namespace {

using Eigen::MatrixXd;
using Eigen::MatrixXi;
namespace fs = std::filesystem;

void octahedron(MatrixXd& V, MatrixXi& F) {
  V.resize(6, 3);
  V << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
  F.resize(8, 3);
  F << 0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5;
}

// A consistently oriented tetrahedron on the given corners.
void tetrahedron(const Eigen::Matrix<double, 4, 3>& corners, MatrixXd& V, MatrixXi& F) {
  V = corners;
  F.resize(4, 3);
  F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
}

void append(MatrixXd& V, MatrixXi& F, const MatrixXd& V2, const MatrixXi& F2) {
  const Eigen::Index n = V.rows(), m = F.rows();
  V.conservativeResize(n + V2.rows(), 3);
  V.bottomRows(V2.rows()) = V2;
  F.conservativeResize(m + F2.rows(), 3);
  F.bottomRows(F2.rows()) = F2.array() + static_cast<int>(n);
}

shape::EvalOptions quick_options() {
  shape::EvalOptions o;
  o.views = 20;
  o.visibility_views = 40;
  o.visibility_resolution = 256;
  o.mesh_samples = 4000;
  o.cad_candidates = 8000;
  return o;
}

// --- mesh quality ---------------------------------------------------------------------------------------

TEST(MeshQuality, FlippedFacesOfADeformedOctahedron) {
  MatrixXd V, D;
  MatrixXi F;
  octahedron(V, F);
  EXPECT_EQ(shape::count_flipped_faces(V, V, F), 0);
  D = V;
  D.row(4) << 0, 0, -2;  // the top vertex pushed through the bottom: its four faces turn over
  EXPECT_EQ(shape::count_flipped_faces(V, D, F), 4);
  std::vector<int> uses_top;  // the faces the list must name: those of vertex 4
  for (int f = 0; f < F.rows(); ++f)
    if ((F.row(f).array() == 4).any()) uses_top.push_back(f);
  EXPECT_EQ(shape::flipped_faces(V, D, F), uses_top);
  D = V;
  D.col(0) *= -1;  // mirrored: a face turns over when its normal has n_x² < n_y² + n_z², here all of them
  EXPECT_EQ(shape::count_flipped_faces(V, D, F), 8);
  D = V;
  D.row(4) << 0, 0, 0;  // collapsed onto the equator: degenerate, not flipped
  EXPECT_EQ(shape::count_flipped_faces(V, D, F), 0);
}

TEST(MeshQuality, FlippedFacesRejectsMismatchedInput) {
  MatrixXd V;
  MatrixXi F;
  octahedron(V, F);
  EXPECT_THROW(shape::count_flipped_faces(V, V.topRows(5), F), shape::Error);
  MatrixXi bad = F;
  bad(0, 0) = 6;
  EXPECT_THROW(shape::count_flipped_faces(V, V, bad), shape::Error);
}

TEST(MeshQuality, SelfIntersectionsOfTwoTetrahedra) {
  Eigen::Matrix<double, 4, 3> a, b;
  a << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  // B's apex pokes up through A's bottom face: B's three side faces each cross that one face of A.
  b << 0.2, 0.2, 0.1, -0.3, -0.3, -1, 1.0, -0.3, -1, -0.3, 1.0, -1;
  MatrixXd V, V2;
  MatrixXi F, F2;
  tetrahedron(a, V, F);
  EXPECT_EQ(shape::count_self_intersections(V, F), 0);
  tetrahedron(b, V2, F2);
  append(V, F, V2, F2);
  EXPECT_EQ(shape::count_self_intersections(V, F), 3);
  // A's bottom face (z = 0, A's face 0 or another, found by its vertices) against B's three side faces.
  const auto pairs = shape::self_intersecting_pairs(V, F);
  ASSERT_EQ(pairs.size(), 3u);
  for (const auto& p : pairs) {
    EXPECT_LT(p[0], 4);  // a face of A ...
    EXPECT_GE(p[1], 4);  // ... with one of B
    EXPECT_TRUE((V(F(p[0], 0), 2) == 0) && (V(F(p[0], 1), 2) == 0) && (V(F(p[0], 2), 2) == 0));
  }
  EXPECT_TRUE(std::is_sorted(pairs.begin(), pairs.end()));
  V.bottomRows(4).col(2).array() -= 1.0;  // moved apart
  EXPECT_EQ(shape::count_self_intersections(V, F), 0);
}

TEST(MeshQuality, SelfIntersectionsOfADentedSphere) {
  MatrixXd V;
  MatrixXi F;
  shape::make_spherified_cube(6, V, F);
  EXPECT_EQ(shape::count_self_intersections(V, F), 0);
  Eigen::Index top;
  V.col(1).maxCoeff(&top);
  V.row(top) << 0, -1.5, 0;  // pulled through the far side of the sphere
  EXPECT_GT(shape::count_self_intersections(V, F), 0);
}

TEST(MeshQuality, SelfIntersectionsRejectsNonManifoldAndBadInput) {
  MatrixXd V(5, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1;
  MatrixXi F(3, 3);  // three faces on the edge (0, 1)
  F << 0, 1, 2, 1, 0, 3, 0, 1, 4;
  EXPECT_THROW(shape::count_self_intersections(V, F), shape::Error);
  MatrixXi repeated(1, 3);
  repeated << 0, 0, 1;
  EXPECT_THROW(shape::count_self_intersections(V, repeated), shape::Error);
  MatrixXd nan = V;
  nan(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(shape::count_self_intersections(nan, F.topRows(1)), shape::Error);
}

// --- sampling and distances --------------------------------------------------------------------------------

TEST(SampleSurface, DeterministicAndOnTheSurface) {
  MatrixXd V;
  MatrixXi F;
  octahedron(V, F);
  const shape::SurfaceSamples a = shape::sample_surface(V, F, 500, 7),
                              b = shape::sample_surface(V, F, 500, 7);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_NE(shape::sample_surface(V, F, 500, 8).points, a.points);
  // The octahedron is |x| + |y| + |z| = 1; every face gets a share near its 1/8 of the area.
  EXPECT_LT((a.points.cwiseAbs().rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  for (int f = 0; f < 8; ++f) EXPECT_NEAR((a.faces.array() == f).count(), 500 / 8.0, 30);
  EXPECT_THROW(shape::sample_surface(V, F, 0, 1), shape::Error);
  EXPECT_THROW(shape::sample_surface(MatrixXd::Zero(6, 3), F, 10, 1), shape::Error);
}

TEST(PointMeshDistance, KnownDistancesAndFaceSelection) {
  MatrixXd V(3, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  MatrixXi F(1, 3);
  F << 0, 1, 2;
  MatrixXd P(3, 3);
  P << 0.2, 0.2, 0.5, 2, 0, 0, -1, -1, 0;
  const Eigen::VectorXd d = shape::point_mesh_distances(P, V, F);
  EXPECT_NEAR(d(0), 0.5, 1e-12);
  EXPECT_NEAR(d(1), 1.0, 1e-12);
  EXPECT_NEAR(d(2), std::sqrt(2.0), 1e-12);
  EXPECT_THROW(shape::point_mesh_distances(P, V, F, {false}), shape::Error);
  EXPECT_THROW(shape::point_mesh_distances(P, V, F, {true, true}), shape::Error);
}

TEST(ClosestPointTree, NearestPointsHintsAndErrors) {
  MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 5, 5;
  MatrixXi F(2, 3);
  F << 0, 1, 2, 3, 3, 3;  // the second face has no area and is skipped
  const shape::ClosestPointTree tree(V, F);
  EXPECT_EQ(tree.triangles(), 1);
  EXPECT_TRUE(
      tree.closest_point(Eigen::Vector3d(0.2, 0.3, 0.7)).isApprox(Eigen::Vector3d(0.2, 0.3, 0), 1e-12));
  EXPECT_TRUE(tree.closest_point(Eigen::Vector3d(2, 2, 0)).isApprox(Eigen::Vector3d(0.5, 0.5, 0), 1e-12));
  // The hint only starts the search.
  for (const Eigen::Vector3d hint :
       {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(9, -9, 3)})
    EXPECT_TRUE(
        tree.closest_point(Eigen::Vector3d(2, 2, 0), hint).isApprox(Eigen::Vector3d(0.5, 0.5, 0), 1e-12));
  EXPECT_NEAR(tree.distance(Eigen::Vector3d(-1, 0, 0)), 1.0, 1e-12);
  EXPECT_THROW(shape::ClosestPointTree(V, F, {false, true}), shape::Error);  // only the zero-area face left
  MatrixXi bad(1, 3);
  bad << 0, 1, 4;
  EXPECT_THROW(shape::ClosestPointTree(V, bad), shape::Error);
}

namespace {

// The nearest point of segment [a, b] to p.
Eigen::Vector3d nearest_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b) {
  const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
  return a + t * (b - a);
}

// The nearest point of triangle abc to p the obvious way: p's projection onto the plane when it falls
// inside (all three sub-triangle orientations agree with the face's), else the nearest of the edges'.
Eigen::Vector3d nearest_on_triangle_reference(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                              const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const Eigen::Vector3d x = p - (p - a).dot(n) / n.squaredNorm() * n;
  if ((b - a).cross(x - a).dot(n) >= 0 && (c - b).cross(x - b).dot(n) >= 0 &&
      (a - c).cross(x - c).dot(n) >= 0)
    return x;
  Eigen::Vector3d best = nearest_on_segment(p, a, b);
  for (const Eigen::Vector3d& q : {nearest_on_segment(p, b, c), nearest_on_segment(p, c, a)})
    if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
  return best;
}

}  // namespace

// The hierarchy's answer against a search over every triangle: a soup of random triangles (slivers,
// near-duplicates, far outliers among them), queries near it, on it, far from it, with hints on the surface,
// off it and nearer than any triangle. Distances agree to rounding; the points too, but for ties.
TEST(ClosestPointTree, MatchesABruteForceSearch) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0), small(-0.05, 0.05);
  const int n = 700;
  MatrixXd V(3 * n, 3);
  MatrixXi F(n, 3);
  for (int f = 0; f < n; ++f) {
    const Eigen::RowVector3d c(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k) V.row(3 * f + k) = c + Eigen::RowVector3d(small(rng), small(rng), small(rng));
    if (f % 7 == 0) V.row(3 * f + 2) = V.row(3 * f) + 1e-4 * (V.row(3 * f + 1) - V.row(3 * f));  // a sliver
    if (f % 50 == 0) V.row(3 * f) *= 30;                                                         // long, far
    F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  const shape::ClosestPointTree tree(V, F);
  ASSERT_EQ(tree.triangles(), n);
  int checked = 0;
  for (int i = 0; i < 600; ++i) {
    const double scale = i % 3 == 0 ? 1.0 : i % 3 == 1 ? 0.1 : 20.0;
    const Eigen::Vector3d q(scale * u(rng), scale * u(rng), scale * u(rng));
    Eigen::Vector3d ref;
    double ref_d2 = std::numeric_limits<double>::infinity();
    for (int f = 0; f < n; ++f) {
      const Eigen::Vector3d p = nearest_on_triangle_reference(
          q, V.row(3 * f).transpose(), V.row(3 * f + 1).transpose(), V.row(3 * f + 2).transpose());
      if ((p - q).squaredNorm() < ref_d2) ref_d2 = (p - q).squaredNorm(), ref = p;
    }
    const double tol = 1e-12 * (1 + q.norm());
    const Eigen::Vector3d on_surface = tree.closest_point(q + Eigen::Vector3d(0.01, -0.02, 0.01));
    for (const Eigen::Vector3d& p : {tree.closest_point(q), tree.closest_point(q, on_surface),
                                     tree.closest_point(q, q + Eigen::Vector3d(1e-9, 0, 0)),  // off, nearer
                                     tree.closest_point(q, Eigen::Vector3d(50, 50, 50))}) {
      EXPECT_NEAR((p - q).norm(), std::sqrt(ref_d2), tol) << i;
      EXPECT_LT((p - ref).norm(), 1e-9 * (1 + q.norm())) << i;
    }
    EXPECT_NEAR(tree.distance(q), std::sqrt(ref_d2), tol);
    ++checked;
  }
  EXPECT_EQ(checked, 600);
  EXPECT_TRUE(tree.closest_point(Eigen::Vector3d(std::nan(""), 0, 0)).array().isNaN().all());
}

// --- evaluate_conversion ---------------------------------------------------------------------------------

TEST(EvaluateConversion, MeshAgainstItselfIsPerfect) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  const shape::ShapeEval e = shape::evaluate_conversion(V, F, V, F, quick_options());
  EXPECT_EQ(e.iou, 1.0);
  EXPECT_EQ(e.iou_min, 1.0);
  EXPECT_LT(e.accuracy, 1e-9);
  EXPECT_LT(e.completeness, 1e-9);
  EXPECT_LT(e.hausdorff95, 1e-9);
  EXPECT_GT(e.cad_outer_samples, 0.99 * quick_options().cad_candidates);  // a convex surface is all outer
  EXPECT_EQ(e.self_intersections, 0);
  EXPECT_FALSE(e.flipped_faces);  // only with a template (evaluate_pairs)
}

TEST(EvaluateConversion, SelfIntersectionsOnlyForManifoldMeshes) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F, 6);
  MatrixXi doubled(F.rows() + 1, 3);
  doubled << F, F.row(0);  // a face repeated with the same winding: not a manifold surface mesh
  EXPECT_FALSE(shape::evaluate_conversion(V, F, V, doubled, quick_options()).self_intersections);
  MatrixXd dented = V;
  Eigen::Index top;
  dented.col(1).maxCoeff(&top);
  dented.row(top) << 0, -1.0, 0;
  EXPECT_GT(shape::evaluate_conversion(V, F, dented, F, quick_options()).self_intersections.value_or(0), 0);
}

TEST(EvaluateConversion, ShiftedCopyLosesIoU) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  MatrixXd shifted = V;
  shifted.col(2).array() += 0.3;  // 30 cm along the car
  const shape::ShapeEval e = shape::evaluate_conversion(V, F, shifted, F, quick_options());
  EXPECT_LT(e.iou, 0.97);
  EXPECT_GT(e.iou, 0.6);
  EXPECT_LT(e.iou_min, e.iou);
  EXPECT_GT(e.chamfer, 0.01);
}

TEST(ViewIoU, AnglesSharesAndRecord) {
  // Eyes around a centre c in SoftRas's angles: behind (−z) is azimuth 0, the sides ±90, the front 180.
  const Eigen::Vector3d c(1, 2, 3);
  const std::vector<Eigen::Vector3d> dirs = {{0, 0, -2}, {2, 0, 0}, {-2, 0, 0},
                                             {0, 0, 2},  {0, 2, 0}, {1, -1, -1}};
  std::vector<shape::Camera> cams(dirs.size());
  std::vector<shape::SilhouetteOverlap> overlaps(dirs.size());
  for (size_t v = 0; v < dirs.size(); ++v) {
    cams[v].eye = c + dirs[v];
    overlaps[v] = {static_cast<long>(50 + v), static_cast<long>(10 * v), 7};
  }
  const auto w = shape::view_ious(cams, c, overlaps);
  ASSERT_EQ(w.size(), dirs.size());
  const double az[] = {0, 90, -90, 180, 0, 45};
  const double el[] = {0, 0, 0, 0, 90, -35.264389682754654};
  for (size_t v = 0; v < w.size(); ++v) {
    EXPECT_EQ(w[v].view, static_cast<int>(v));
    EXPECT_NEAR(w[v].azimuth_deg, az[v], 1e-9) << v;
    EXPECT_NEAR(w[v].elevation_deg, el[v], 1e-9) << v;
    const long n = overlaps[v].both + overlaps[v].only_a + overlaps[v].only_b;
    EXPECT_EQ(w[v].union_pixels, n);
    EXPECT_DOUBLE_EQ(w[v].iou, static_cast<double>(overlaps[v].both) / n);
    EXPECT_DOUBLE_EQ(w[v].false_positive_share, static_cast<double>(overlaps[v].only_a) / n);
    EXPECT_DOUBLE_EQ(w[v].false_negative_share, 7.0 / n);
  }
  // The record: JSON with the field names, read back to the same values.
  const nlohmann::json j = w[5];
  EXPECT_EQ(j.at("false_positive_share"), w[5].false_positive_share);
  const auto back = j.get<shape::ViewIoU>();
  EXPECT_EQ(back.view, 5);
  EXPECT_EQ(back.azimuth_deg, w[5].azimuth_deg);
  EXPECT_EQ(back.union_pixels, w[5].union_pixels);
  EXPECT_THROW(j.at("iou").get<shape::ViewIoU>(), nlohmann::json::exception);
  // Bad input.
  overlaps.pop_back();
  EXPECT_THROW(shape::view_ious(cams, c, overlaps), shape::Error);
  overlaps.push_back({});
  EXPECT_THROW(shape::view_ious(cams, c, overlaps), shape::Error);  // a view covering no pixel
  overlaps.back() = {1, 0, 0};
  cams.back().eye = c;
  EXPECT_THROW(shape::view_ious(cams, c, overlaps), shape::Error);  // an eye at the centre
}

TEST(EvaluateConversion, PerViewRecordsSayTooFatOrMissing) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  const shape::EvalOptions o = quick_options();
  std::vector<shape::ViewIoU> views = {shape::ViewIoU{}};  // overwritten
  // A mesh inside the CAD misses pixels only (false negatives), one around it only adds them.
  const shape::ShapeEval thin = shape::evaluate_conversion(V, F, 0.9 * V, F, o, &views);
  ASSERT_EQ(views.size(), static_cast<size_t>(o.views));
  double sum = 0, worst = 1;
  for (const auto& w : views) {
    EXPECT_EQ(w.false_positive_share, 0.0);
    EXPECT_GT(w.false_negative_share, 0.0);
    EXPECT_NEAR(w.iou + w.false_positive_share + w.false_negative_share, 1.0, 1e-12);
    sum += w.iou, worst = std::min(worst, w.iou);
  }
  EXPECT_DOUBLE_EQ(thin.iou, sum / views.size());
  EXPECT_EQ(thin.iou_min, worst);
  const shape::ShapeEval fat = shape::evaluate_conversion(V, F, 1.1 * V, F, o, &views);
  for (const auto& w : views) {
    EXPECT_GT(w.false_positive_share, 0.0);
    EXPECT_EQ(w.false_negative_share, 0.0);
  }
  // Without the output, the same figures.
  EXPECT_EQ(shape::evaluate_conversion(V, F, 1.1 * V, F, o).iou, fat.iou);
  // The directions are those of the evaluation's cameras.
  const auto cams = shape::cameras_around(shape::cad_framing(V, F), o.views, o);
  const Eigen::Vector3d d = (cams[3].eye - shape::cad_framing(V, F).centre).normalized();
  EXPECT_NEAR(std::sin(views[3].elevation_deg * M_PI / 180), d.y(), 1e-12);
}

TEST(EvaluateConversion, OffsetSphereGivesTheOffset) {
  MatrixXd V;
  MatrixXi F;
  shape::make_spherified_cube(16, V, F);
  V *= 2.0;
  const MatrixXd outer = V * 1.05;  // 10 cm further out everywhere
  const shape::ShapeEval e = shape::evaluate_conversion(V, F, outer, F, quick_options());
  EXPECT_NEAR(e.accuracy, 0.1, 0.003);
  EXPECT_NEAR(e.completeness, 0.1, 0.003);
  EXPECT_DOUBLE_EQ(e.chamfer, 0.5 * (e.accuracy + e.completeness));
  EXPECT_NEAR(e.hausdorff95, 0.1, 0.005);
  EXPECT_LT(e.iou, 0.95);
}

TEST(EvaluateConversion, InteriorPartsAreNotOuterSurface) {
  MatrixXd V, inner;
  MatrixXi F, innerF;
  shape::test::car_ellipsoid(V, F);
  shape::test::car_ellipsoid(inner, innerF, 4);
  inner *= 0.4;  // a part no camera sees, like a seat inside a closed body
  MatrixXd cadV = V;
  MatrixXi cadF = F;
  append(cadV, cadF, inner, innerF);
  const shape::ShapeEval e = shape::evaluate_conversion(cadV, cadF, V, F, quick_options());
  EXPECT_EQ(e.iou, 1.0);
  EXPECT_LT(e.completeness, 1e-9);  // the hidden part is not counted as missing from the converted mesh
  EXPECT_LT(e.accuracy, 1e-9);
  EXPECT_LT(e.cad_outer_area, 0.9 * e.cad_area);
}

TEST(EvaluateConversion, BadInputThrows) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F, 4);
  MatrixXd nan = V;
  nan(3, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(shape::evaluate_conversion(V, F, nan, F), shape::Error);
  EXPECT_THROW(shape::evaluate_conversion(V, F, V, MatrixXi(0, 3)), shape::Error);
  EXPECT_THROW(shape::evaluate_conversion(MatrixXd::Ones(V.rows(), 3), F, V, F),
               shape::Error);  // zero extent
  shape::EvalOptions o;
  o.views = 0;
  EXPECT_THROW(shape::evaluate_conversion(V, F, V, F, o), shape::Error);
  o = {};
  o.camera_distance = 0.5;
  EXPECT_THROW(shape::evaluate_conversion(V, F, V, F, o), shape::Error);
}

TEST(EvaluateConversion, RealCarAgainstGsnetRelease) {
  SHAPEKIT_REQUIRE_SHARED();
  MatrixXd cadV, V;
  MatrixXi cadF, F;
  shape::read_mesh(shape::test::apollo_dir() / "car_models_json" / "aodi-a6.json", cadV, cadF);
  shape::read_mesh(shape::test::gsnet_dir() / "car_deform_result" / "17.obj", V, F);  // id 17 = aodi-a6
  V /= 0.35;
  shape::EvalOptions o = quick_options();
  o.views = 100;
  const shape::ShapeEval e = shape::evaluate_conversion(cadV, cadF, V, F, o);
  EXPECT_GT(e.iou, 0.9);
  EXPECT_LT(e.chamfer, 0.1);
  // GSNet's mesh left in its 0.35 scale is far off: the measure must see it.
  const shape::ShapeEval wrong = shape::evaluate_conversion(cadV, cadF, V * 0.35, F, o);
  EXPECT_LT(wrong.iou, 0.5);
  EXPECT_GT(wrong.chamfer, 0.3);
}

// --- matching and the set --------------------------------------------------------------------------------

void write_tiny_obj(const fs::path& path) {
  MatrixXd V;
  MatrixXi F;
  octahedron(V, F);
  shape::write_obj(path, V, F);
}

TEST(MatchMeshes, ByStemAndByModelTable) {
  shape::test::TempDir cad("eval-cad"), meshes("eval-meshes");
  write_tiny_obj(cad / "alpha.obj");
  write_tiny_obj(cad / "beta.obj");
  std::ofstream(cad / "README.txt") << "not a mesh\n";
  write_tiny_obj(meshes / "alpha.obj");
  write_tiny_obj(meshes / "gamma.obj");
  std::ofstream(meshes / "alpha.json") << "{}\n";  // deform's sidecar, not selected by *.obj
  shape::MeshMatch m = shape::match_meshes(cad.path(), meshes.path());
  ASSERT_EQ(m.pairs.size(), 1u);
  EXPECT_EQ(m.pairs[0].name, "alpha");
  EXPECT_EQ(m.pairs[0].mesh, meshes / "alpha.obj");
  EXPECT_EQ(m.missing_meshes, std::vector<std::string>{"beta"});
  EXPECT_EQ(m.missing_cad, std::vector<std::string>{"gamma.obj"});
  EXPECT_THROW(shape::match_meshes(cad.path(), meshes.path(), "z*.obj"), shape::Error);  // nothing selected

  std::ofstream(cad / "models.csv") << "id,name,category,category_id\n3,beta,2x,0\n";
  write_tiny_obj(meshes / "3.obj");
  write_tiny_obj(meshes / "4.obj");
  m = shape::match_meshes(cad.path(), meshes.path(), "*.obj", cad / "models.csv");
  ASSERT_EQ(m.pairs.size(), 1u);
  EXPECT_EQ(m.pairs[0].name, "beta");
  EXPECT_EQ(m.missing_meshes, std::vector<std::string>{"alpha"});
  EXPECT_EQ(m.missing_cad, (std::vector<std::string>{"4.obj", "alpha.obj", "gamma.obj"}));
}

TEST(MatchMeshes, BadFoldersAndAmbiguities) {
  shape::test::TempDir cad("eval-cad"), meshes("eval-meshes");
  EXPECT_THROW(shape::match_meshes(cad / "absent", meshes.path()), shape::Error);
  EXPECT_THROW(shape::match_meshes(cad.path(), meshes / "absent"), shape::Error);
  EXPECT_THROW(shape::match_meshes(cad.path(), meshes.path()), shape::Error);  // both empty: no match
  write_tiny_obj(cad / "alpha.obj");
  write_tiny_obj(cad / "alpha.ply");
  write_tiny_obj(meshes / "alpha.obj");
  EXPECT_THROW(shape::match_meshes(cad.path(), meshes.path()), shape::Error);  // two CAD files, one stem
}

TEST(EvaluatePairs, FailuresStayPerCarAndSummaryUsesTheRest) {
  shape::test::TempDir dir("eval-pairs");
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F, 6);
  shape::write_obj(dir / "cad.obj", V, F);
  shape::write_obj(dir / "half.obj", V * 0.5, F);
  std::ofstream(dir / "broken.obj") << "v 0 0 0\nf 1 2 3\n";
  const std::vector<shape::MeshPair> pairs = {{"a", dir / "cad.obj", dir / "half.obj"},
                                              {"b", dir / "cad.obj", dir / "broken.obj"},
                                              {"c", dir / "cad.obj", dir / "half.obj"}};
  const auto cars = shape::evaluate_pairs(pairs, 2.0, quick_options(), 2);  // scale 2 restores the CAD
  ASSERT_EQ(cars.size(), 3u);
  ASSERT_TRUE(cars[0].result && cars[2].result);
  EXPECT_FALSE(cars[1].result);
  EXPECT_NE(cars[1].error.find("broken.obj"), std::string::npos);
  EXPECT_EQ(cars[0].result->iou, 1.0);
  const shape::EvalSummary s = shape::summarize(cars);
  EXPECT_EQ(s.evaluated, 2);
  EXPECT_EQ(s.failed, 1);
  EXPECT_EQ(s.mean.iou, 1.0);
  EXPECT_THROW(shape::evaluate_pairs(pairs, 0.0, quick_options()), shape::Error);
  // Per-view records only when asked for, and only for the cars evaluated.
  EXPECT_TRUE(cars[0].views.empty());
  const auto per_view = shape::evaluate_pairs(pairs, 2.0, quick_options(), 2, {}, true);
  ASSERT_EQ(per_view[0].views.size(), static_cast<size_t>(quick_options().views));
  EXPECT_EQ(per_view[0].views[0].iou, 1.0);
  EXPECT_TRUE(per_view[1].views.empty());
  EXPECT_EQ(per_view[2].result->iou, cars[2].result->iou);
}

TEST(EvalCli, PerViewRecordsInTheJson) {
  shape::test::TempDir dir("eval-per-view");
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F, 6);
  fs::create_directory(dir / "cad");
  fs::create_directory(dir / "meshes");
  shape::write_obj(dir / "cad" / "alpha.obj", V, F);
  shape::write_obj(dir / "meshes" / "alpha.obj", 0.9 * V, F);
  const std::string args = "eval --cad '" + (dir / "cad").string() + "' --meshes '" +
                           (dir / "meshes").string() + "' --views 12 --samples 500 --json '" +
                           (dir / "e.json").string() + "'";
  auto r = shape::test::run_cli(args);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(nlohmann::json::parse(std::ifstream(dir / "e.json"))["cars"][0].contains("views"));
  r = shape::test::run_cli(args + " --per-view");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("false-negative share"), std::string::npos) << r.output;
  const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir / "e.json"));
  const auto views = j["cars"][0]["views"].get<std::vector<shape::ViewIoU>>();
  ASSERT_EQ(views.size(), 12u);
  double sum = 0;
  for (const auto& w : views) {
    sum += w.iou;
    EXPECT_EQ(w.false_positive_share, 0.0);
  }
  EXPECT_NEAR(sum / 12, j["cars"][0]["result"]["iou"].get<double>(), 1e-12);
}

TEST(EvaluatePairs, FlippedFacesAgainstATemplate) {
  shape::test::TempDir dir("eval-flips");
  MatrixXd V;
  MatrixXi F;
  shape::make_spherified_cube(6, V, F);
  shape::write_obj(dir / "template.obj", V, F);
  MatrixXd mirrored = V;
  mirrored.col(0) *= -1;  // the faces facing ±y and ±z turn over, the silhouettes are unchanged
  shape::write_obj(dir / "mirrored.obj", mirrored, F);
  MatrixXd other;
  MatrixXi otherF;
  shape::test::car_ellipsoid(other, otherF, 5);
  shape::write_obj(dir / "other.obj", other, otherF);
  const std::vector<shape::MeshPair> pairs = {{"a", dir / "template.obj", dir / "mirrored.obj"},
                                              {"b", dir / "template.obj", dir / "other.obj"}};
  const auto cars = shape::evaluate_pairs(pairs, 1.0, quick_options(), 1, dir / "template.obj");
  ASSERT_TRUE(cars[0].result);
  const int flipped = shape::count_flipped_faces(V, mirrored, F);
  EXPECT_GT(flipped, 0);
  EXPECT_EQ(cars[0].result->flipped_faces, flipped);
  EXPECT_EQ(cars[0].result->iou, 1.0);
  EXPECT_FALSE(cars[1].result);
  EXPECT_NE(cars[1].error.find("not the template's"), std::string::npos) << cars[1].error;
  const shape::EvalSummary s = shape::summarize(cars);
  EXPECT_EQ(s.flipped_checked, 1);
  EXPECT_EQ(s.flipped_faces_total, flipped);
  EXPECT_THROW(shape::evaluate_pairs(pairs, 1.0, quick_options(), 1, dir / "absent.obj"), shape::Error);
}

// --- CLI --------------------------------------------------------------------------------------------------

TEST(EvalCli, MissingFoldersAndNoMatches) {
  shape::test::TempDir dir("eval-cli");
  auto r = shape::test::run_cli("eval --cad '" + (dir / "nope").string() + "' --meshes '" +
                                dir.path().string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("not a directory"), std::string::npos) << r.output;
  fs::create_directory(dir / "cad");
  write_tiny_obj(dir / "cad" / "alpha.obj");
  r = shape::test::run_cli("eval --cad '" + (dir / "cad").string() + "' --meshes '" + dir.path().string() +
                           "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("corresponds to a CAD model"), std::string::npos) << r.output;
}

TEST(EvalCli, GsnetReleaseThroughModelTable) {
  SHAPEKIT_REQUIRE_SHARED();
  shape::test::TempDir dir("eval-cli");
  fs::copy_file(shape::test::gsnet_dir() / "car_deform_result" / "17.obj", dir / "17.obj");
  std::ofstream(dir / "18.obj") << "v 0 0 0\n";   // unreadable: fails on its own
  std::ofstream(dir / "999.obj") << "v 0 0 0\n";  // no such id
  const fs::path json = dir / "out" / "eval.json";
  const auto r = shape::test::run_cli(
      "eval --cad '" + (shape::test::apollo_dir() / "car_models_json").string() + "' --meshes '" +
      dir.path().string() + "' --models '" + (shape::test::apollo_dir() / "car_models.csv").string() +
      "' --scale 2.857142857142857 --views 30 --json '" + json.string() + "'");
  EXPECT_EQ(r.status, 1) << r.output;  // one car failed
  EXPECT_NE(r.output.find("aodi-a6"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("FAILED"), std::string::npos) << r.output;
  EXPECT_NE(
      r.output.find("1 evaluated, 1 failed, 77 CAD models without a mesh, 1 meshes without a CAD model"),
      std::string::npos)
      << r.output;
  std::ifstream in(json);
  ASSERT_TRUE(in) << "no JSON written";
  const nlohmann::json j = nlohmann::json::parse(in);
  ASSERT_EQ(j["cars"].size(), 2u);
  EXPECT_EQ(j["cars"][0]["name"], "aodi-a6");
  EXPECT_GT(j["cars"][0]["result"]["iou"].get<double>(), 0.9);
  EXPECT_TRUE(j["cars"][1].contains("error"));
  EXPECT_EQ(j["summary"]["evaluated"], 1);
  EXPECT_EQ(j["missing_cad"], nlohmann::json::array({"999.obj"}));
  EXPECT_EQ(j["options"]["views"], 30);
}

}  // namespace
