// The template's mirror map: exact on the default template, refused on SoftRas's sphere and on broken
// symmetry, and the asymmetry measure.
#include <Eigen/Geometry>

#include <random>
#include "libshape/core/error.h"

#include "libshape/io/read_mesh.h"
#include "libshape/pca/pca.h"
#include "libshape/template/load_template.h"
#include "libshape/template/mirror_map.h"
#include "libshape/template/mirror_record.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

using namespace shape;

namespace {

// Brute force: for each vertex, the index of the vertex nearest its mirror image about x = 0.
Eigen::VectorXi nearest_mirror(const Eigen::MatrixXd& V) {
  Eigen::VectorXi m(V.rows());
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::RowVector3d t(-V(i, 0), V(i, 1), V(i, 2));
    (V.rowwise() - t).rowwise().squaredNorm().minCoeff(&m(i));
  }
  return m;
}

}  // namespace

TEST(MirrorMap, DefaultTemplateIsExactAboutXWithMirroredFaces) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  load_template("", V, F);
  const MirrorMap m = mirror_map(V, F);
  ASSERT_TRUE(m.symmetric()) << m.reason;
  ASSERT_EQ(m.vertex.size(), 1352);
  ASSERT_EQ(m.face.size(), 2700);
  EXPECT_EQ(m.vertex, nearest_mirror(V));
  EXPECT_NEAR(m.plane_x, 0.0, 1e-15);
  EXPECT_EQ(m.max_error, 0.0);  // bit-exact pairs
  EXPECT_EQ(m.on_plane, 0);     // n = 15 is odd: no lattice line at x = 0
  for (int i = 0; i < V.rows(); ++i) {
    EXPECT_EQ(m.vertex(m.vertex(i)), i);
    EXPECT_NE(m.vertex(i), i);
    EXPECT_EQ(V(m.vertex(i), 0), -V(i, 0));
    EXPECT_EQ(V(m.vertex(i), 1), V(i, 1));
    EXPECT_EQ(V(m.vertex(i), 2), V(i, 2));
  }
  // Every face mirrors onto a face except the two triangles of each quad the plane cuts: 15 quads on each
  // of the four cube faces x = 0 crosses.
  EXPECT_EQ(m.unmatched_faces, 120);
  for (int f = 0; f < F.rows(); ++f) {
    const int g = m.face(f);
    const bool cut = V(F(f, 0), 0) * V(F(f, 1), 0) < 0 || V(F(f, 0), 0) * V(F(f, 2), 0) < 0;
    EXPECT_EQ(g < 0, cut) << "face " << f;
    if (g < 0) continue;
    EXPECT_EQ(m.face(g), f);
    // The mirror face holds the mirrored vertices, orientation reversed.
    auto normal = [&](int h) {
      const Eigen::Vector3d a = V.row(F(h, 0)), b = V.row(F(h, 1)), c = V.row(F(h, 2));
      return Eigen::Vector3d((b - a).cross(c - a));
    };
    const Eigen::Vector3d n = normal(f), ng = normal(g);
    EXPECT_NEAR(ng.x(), -n.x(), 1e-12);
    EXPECT_NEAR(ng.y(), n.y(), 1e-12);
    EXPECT_NEAR(ng.z(), n.z(), 1e-12);
  }
  EXPECT_EQ(mirror_asymmetry(V, m.vertex, 0.0), 0.0);
}

TEST(MirrorMap, EvenResolutionHasVerticesOnThePlaneMappingToThemselves) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(4, V, F);
  const MirrorMap m = mirror_map(V, F);
  ASSERT_TRUE(m.symmetric()) << m.reason;
  int on_plane = 0;
  for (int i = 0; i < V.rows(); ++i)
    if (std::abs(V(i, 0)) < 1e-12) {
      ++on_plane;
      EXPECT_EQ(m.vertex(i), i);
    }
  EXPECT_GT(on_plane, 0);
  EXPECT_EQ(m.on_plane, on_plane);
}

TEST(MirrorMap, PlaneFollowsTheBoundingBoxNotTheOrigin) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  const MirrorMap m0 = mirror_map(V, F);
  V.col(0).array() += 0.25;
  V *= 3.0;
  const MirrorMap m = mirror_map(V, F);
  ASSERT_TRUE(m.symmetric()) << m.reason;
  EXPECT_NEAR(m.plane_x, 0.75, 1e-12);
  EXPECT_EQ(m.vertex, m0.vertex);
}

TEST(MirrorMap, MovedVertexBreaksSymmetryWithAReason) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  V(100, 1) += 1e-6;  // above the default tolerance (1e-9 of the diagonal, ~3.5e-9)
  const MirrorMap m = mirror_map(V, F);
  EXPECT_FALSE(m.symmetric());
  EXPECT_EQ(m.vertex.size(), 0);
  EXPECT_EQ(m.face.size(), 0);
  EXPECT_EQ(m.unmatched_vertices, 2);  // vertex 100 and its former partner
  EXPECT_NE(m.reason.find("2 of 1352 vertices"), std::string::npos) << m.reason;
  // A looser tolerance accepts it again.
  EXPECT_TRUE(mirror_map(V, F, 1e-5).symmetric());
}

TEST(MirrorMap, AllThreeAxesAsExactAsTheVertices) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  for (int axis : {1, 2}) {
    Eigen::MatrixXd W = V;
    W.col(0).swap(W.col(axis));
    const MirrorMap m = mirror_map(W, F);
    ASSERT_TRUE(m.symmetric()) << m.reason;
    EXPECT_EQ(m.unmatched_faces, 120) << "axis " << axis;
  }
}

TEST(MirrorMap, FlippedDiagonalBreaksTheFaceMap) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  // Faces 0 and 1 are one quad's two triangles; re-split it along its other diagonal.
  const int a = F(0, 0), b = F(0, 1), c = F(0, 2), d = F(1, 2);
  ASSERT_EQ(F(1, 0), a);
  ASSERT_EQ(F(1, 1), c);
  F.row(0) << a, b, d;
  F.row(1) << b, c, d;
  const MirrorMap m = mirror_map(V, F);
  ASSERT_TRUE(m.symmetric());
  EXPECT_EQ(m.unmatched_faces, 120 + 4);  // the two new faces and the mirror quad's two faces
  EXPECT_EQ(m.face(0), -1);
  EXPECT_EQ(m.face(1), -1);
}

TEST(MirrorMap, SoftRasSphereHasNoMirrorPairs) {
  const auto path = test::shared_dir() / "reference" / "softras" / "sphere_1352.obj";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "shared data not found at " << test::shared_dir();
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  read_mesh(path, V, F);
  const MirrorMap m = mirror_map(V, F);
  EXPECT_FALSE(m.symmetric());
  EXPECT_FALSE(m.reason.empty());
  EXPECT_GT(m.unmatched_vertices, 1000) << m.reason;
}

TEST(MirrorMap, AsymmetryIsTheMeanMirrorDistance) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  const MirrorMap m = mirror_map(V, F);
  ASSERT_TRUE(m.symmetric());
  Eigen::MatrixXd W = V;
  W(7, 2) += 0.3;  // breaks the pair (7, m(7)): both terms of the pair see 0.3
  EXPECT_NEAR(mirror_asymmetry(W, m.vertex, 0.0), 2 * 0.3 / 1352, 1e-12);
  // A shift along x is an asymmetry about the fixed plane x = 0 (2·0.1 per vertex) but none about x = 0.1.
  W = V;
  W.col(0).array() += 0.1;
  EXPECT_NEAR(mirror_asymmetry(W, m.vertex, 0.0), 0.2, 1e-12);
  EXPECT_NEAR(mirror_asymmetry(W, m.vertex, 0.1), 0.0, 1e-12);
}

TEST(MirrorMap, WriteMirrorImagesCopiesTheSmallerIdOfEachNamedPair) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(4, V, F);  // even: vertices on the plane x = 0
  const MirrorMap m = mirror_map(V, F);
  ASSERT_TRUE(m.symmetric());
  ASSERT_GT(m.on_plane, 0);
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 0.05);
  Eigen::MatrixXd W = V;
  for (Eigen::Index i = 0; i < W.size(); ++i) W(i) += g(rng);
  ASSERT_GT(mirror_asymmetry(W, m.vertex, 0.0), 0.01);
  // One pair named by its larger id, one vertex on the plane: only those change.
  int a = -1, p = -1;
  for (int v = 0; v < V.rows() && (a < 0 || p < 0); ++v) {
    if (m.vertex[v] > v && a < 0) a = v;
    if (m.vertex[v] == v && p < 0) p = v;
  }
  Eigen::MatrixXd X = W;
  write_mirror_images(m.vertex, {m.vertex[a], p}, X);
  EXPECT_TRUE(X.row(a) == W.row(a));
  EXPECT_TRUE(X.row(m.vertex[a]) == Eigen::RowVector3d(-W(a, 0), W(a, 1), W(a, 2)));
  EXPECT_EQ(X(p, 0), 0.0);
  EXPECT_EQ(X(p, 1), W(p, 1));
  int changed = 0;
  for (int v = 0; v < V.rows(); ++v) changed += X.row(v) != W.row(v);
  EXPECT_EQ(changed, 2);
  // Every vertex named: exactly symmetric, the smaller ids untouched; an empty map changes nothing.
  std::vector<int> all(V.rows());
  for (int v = 0; v < V.rows(); ++v) all[v] = v;
  X = W;
  write_mirror_images(m.vertex, all, X);
  EXPECT_EQ(mirror_asymmetry(X, m.vertex, 0.0), 0.0);
  for (int v = 0; v < V.rows(); ++v)
    if (m.vertex[v] > v) EXPECT_TRUE(X.row(v) == W.row(v)) << v;
  X = W;
  write_mirror_images(Eigen::VectorXi(), all, X);
  EXPECT_TRUE(X == W);
}

TEST(MirrorMap, BadInputThrows) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(2, V, F);
  EXPECT_THROW(mirror_map(Eigen::MatrixXd(0, 3), F), Error);
  Eigen::MatrixXd Vn = V;
  Vn(0, 0) = NAN;
  EXPECT_THROW(mirror_map(Vn, F), Error);
  Eigen::MatrixXi Fb = F;
  Fb(0, 0) = static_cast<int>(V.rows());
  EXPECT_THROW(mirror_map(V, Fb), Error);
  EXPECT_THROW(mirror_map(V, F, 0.0), Error);
  EXPECT_THROW(mirror_asymmetry(V, Eigen::VectorXi::Zero(3), 0.0), Error);
  EXPECT_THROW(mirror_asymmetry(V, Eigen::VectorXi::Constant(V.rows(), -1), 0.0), Error);
}

TEST(MirrorMap, RecordAndNpyRoundTrip) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  const MirrorMap m = mirror_map(V, F);
  const MirrorRecord r = make_mirror_record(m, "mirror.npy");
  EXPECT_TRUE(r.symmetric);
  EXPECT_EQ(r.pairs, 676);
  EXPECT_EQ(r.map.size(), 1352u);
  const MirrorRecord back = nlohmann::json(r).get<MirrorRecord>();
  EXPECT_EQ(nlohmann::json(back), nlohmann::json(r));
  test::TempDir dir;
  write_mirror_npy(dir / "mirror.npy", m.vertex);
  EXPECT_EQ(read_mirror_npy(dir / "mirror.npy", 1352), m.vertex);
  EXPECT_THROW(read_mirror_npy(dir / "mirror.npy", 1000), Error);
  Eigen::VectorXi bad = m.vertex;
  std::swap(bad(0), bad(1));  // no longer an involution
  write_mirror_npy(dir / "bad.npy", bad);
  try {
    read_mirror_npy(dir / "bad.npy", 1352);
    FAIL() << "accepted a map that is not an involution";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("bad.npy"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("involution"), std::string::npos) << e.what();
  }
  EXPECT_NE(mirror_map_problem({0, 5}, 2).find("outside"), std::string::npos);
  // Not symmetric: no map, the reason kept.
  Eigen::MatrixXd W = V;
  W(3, 2) += 0.01;
  const MirrorRecord none = make_mirror_record(mirror_map(W, F), "mirror.npy");
  EXPECT_FALSE(none.symmetric);
  EXPECT_TRUE(none.map.empty());
  EXPECT_TRUE(none.file.empty());
  EXPECT_FALSE(none.reason.empty());
}

namespace {

// Row-flattened mirror image of a flattened mesh x (x0 y0 z0 x1 ...): vertex i takes vertex map(i) reflected
// about x = 0.
Eigen::RowVectorXd mirrored(const Eigen::RowVectorXd& x, const Eigen::VectorXi& map) {
  Eigen::RowVectorXd y(x.size());
  for (Eigen::Index i = 0; i < map.size(); ++i) {
    y(3 * i) = -x(3 * map(i));
    y(3 * i + 1) = x(3 * map(i) + 1);
    y(3 * i + 2) = x(3 * map(i) + 2);
  }
  return y;
}

}  // namespace

TEST(ShapeSymmetry, PcaOfSymmetricShapesHasSymmetricMeanAndComponents) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  make_spherified_cube(15, V, F);
  const Eigen::VectorXi map = mirror_map(V, F).vertex;
  Eigen::RowVectorXd base(3 * V.rows());
  for (Eigen::Index i = 0; i < V.rows(); ++i) base.segment<3>(3 * i) = V.row(i);
  // 12 random shapes, each made symmetric by averaging with its mirror image.
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 0.05);
  Eigen::MatrixXd X(12, base.size()), A(12, base.size());
  for (int s = 0; s < 12; ++s) {
    Eigen::RowVectorXd x = base;
    for (Eigen::Index j = 0; j < x.size(); ++j) x(j) += g(rng);
    A.row(s) = x;
    X.row(s) = 0.5 * (x + mirrored(x, map));
    ASSERT_LT((X.row(s) - mirrored(X.row(s), map)).cwiseAbs().maxCoeff(), 1e-15);
  }
  PcaOptions o;
  o.max_components = 10;
  o.explained_variance = 1.0;
  const PcaModel m = fit_pca(X, o);
  ASSERT_EQ(m.size(), 10);
  EXPECT_LT((m.mean - mirrored(m.mean, map)).cwiseAbs().maxCoeff(), 1e-12);
  for (int c = 0; c < m.size(); ++c)
    EXPECT_LT((m.components.row(c) - mirrored(m.components.row(c), map)).cwiseAbs().maxCoeff(), 1e-9)
        << "component " << c;
  // The test can fail: the raw (asymmetric) shapes give components that are not symmetric.
  const PcaModel a = fit_pca(A, o);
  EXPECT_GT((a.components.row(0) - mirrored(a.components.row(0), map)).cwiseAbs().maxCoeff(), 1e-3);
}
