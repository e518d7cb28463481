// libshape/runtime: loading bundles (ours and GSNet's release), the blend against an independent
// computation, refused bundles, Jacobians against finite differences, the projection convention.
#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/QR>

#include "libshape/core/error.h"
#include "libshape/io/annotations.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/car_models.h"
#include "libshape/io/npy.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/landmarks/landmarks_record.h"
#include "libshape/runtime/reprojection.h"
#include "libshape/runtime/scene_terms.h"
#include "libshape/runtime/shape_basis.h"
#include "tests/test_support.h"

namespace fs = std::filesystem;
using namespace shape;

namespace {

constexpr double kGsnetScale = 1.0 / 0.35;

Intrinsics apollo_intrinsics() {
  Intrinsics K;
  K.fx = 2304.5479;
  K.fy = 2305.8757;
  K.cx = 1686.2379;
  K.cy = 1354.9849;
  K.width = 3384;
  K.height = 2710;
  return K;
}

// A small bundle in our layout: two clusters (3 and 2 components) on a 120-vertex mesh, int64 landmarks,
// a wheels.json. Each test mutates what it needs.
struct SyntheticBundle {
  static constexpr int n = 120;
  test::TempDir dir{"shapekit-runtime"};
  std::vector<Eigen::MatrixXd> means;
  std::vector<Eigen::MatrixXd> bases;  // n_k × 3n, orthonormal rows
  Eigen::MatrixXi F;
  std::vector<double> landmarks;

  SyntheticBundle() {
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    F.resize(n - 2, 3);
    for (int i = 0; i < n - 2; ++i) F.row(i) << i, i + 1, i + 2;
    for (int k = 0; k < 2; ++k) {
      Eigen::MatrixXd M(n, 3);
      for (int i = 0; i < M.size(); ++i) M.data()[i] = g(rng);
      means.push_back(M);
      Eigen::MatrixXd G(3 * n, 3 - k);
      for (int i = 0; i < G.size(); ++i) G.data()[i] = g(rng);
      const Eigen::MatrixXd Q = Eigen::HouseholderQR<Eigen::MatrixXd>(G).householderQ() *
                                Eigen::MatrixXd::Identity(3 * n, G.cols());
      bases.push_back(Q.transpose());
    }
    for (int j = 0; j < 66; ++j)
      for (int t = 0; t < 3; ++t) {
        landmarks.push_back((j * 7 + t) % n);
        landmarks.push_back(10 - t);
      }
    for (int k = 0; k < 2; ++k) {
      write_mean(k, means[k]);
      write_basis(k, bases[k]);
    }
    write_landmarks(landmarks, {66, 3, 2});
    WheelRegions w;
    w.num_vertices = n;
    w.radius = 0.3;
    for (int i = 0; i < 4; ++i) w.vertices[i] = {i, i + 4, i + 8};
    write_wheel_regions(dir / "wheels.json", w);
  }
  fs::path mean_file(int k) const {
    return dir / "merge_mean_car_shape" / ("merge_mean_car_model_" + std::to_string(k) + ".obj");
  }
  fs::path basis_file(int k) const {
    return dir / "pca_components" / ("new_merge_" + std::to_string(k) + "_components.npy");
  }
  fs::path landmark_file() const { return dir / "kpts_mapping" / "kpts_mapping.npy"; }
  void write_mean(int k, const Eigen::MatrixXd& M) const {
    write_obj(mean_file(k), M, F.topRows(M.rows() - 2));
  }
  void write_basis(int k, const Eigen::MatrixXd& B) const {
    const std::size_t verts = static_cast<std::size_t>(B.cols() / 3);
    std::vector<double> v;
    for (Eigen::Index r = 0; r < B.rows(); ++r)
      for (Eigen::Index c = 0; c < B.cols(); ++c) v.push_back(B(r, c));
    write_npy(basis_file(k), make_npy_float64({static_cast<std::size_t>(B.rows()), verts, 3}, v));
  }
  void write_landmarks(const std::vector<double>& v, std::vector<std::size_t> shape) const {
    write_npy(landmark_file(), make_npy_int64(std::move(shape), v));
  }
  // kpts_mapping/surface_points.json: landmark j on face (5j) mod (n − 2) with uneven weights.
  SurfacePointsRecord surface_points() const {
    SurfacePointsRecord r;
    r.meaning = "test";
    r.vertex_count = n;
    r.face_count = static_cast<int>(F.rows());
    for (int j = 0; j < 66; ++j) {
      const int f = (5 * j) % static_cast<int>(F.rows());
      r.landmark_vertices.push_back(static_cast<int>(landmarks[6 * j]));
      const double a = 0.1 + 0.005 * j, b = 0.5 - 0.003 * j;
      r.points.push_back({f, {F(f, 0), F(f, 1), F(f, 2)}, {a, b, 1 - a - b}});
    }
    return r;
  }
  void write_surface_points(const SurfacePointsRecord& r) const {
    write_text_atomically(dir / "kpts_mapping" / "surface_points.json", nlohmann::json(r).dump());
  }
};

// Expects load to throw shape::Error whose message contains every one of `parts`.
void expect_refused(const fs::path& dir, const std::vector<std::string>& parts, ShapeBasisOptions o = {}) {
  try {
    ShapeBasis::load(dir, o);
    ADD_FAILURE() << "loaded an inconsistent bundle; expected an error mentioning " << parts.front();
  } catch (const Error& e) {
    for (const auto& p : parts) EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

// The blend computed the slow, obvious way from the bundle's files.
Eigen::MatrixXd independent_blend(const fs::path& dir, int K, const Eigen::VectorXd& p,
                                  const std::vector<Eigen::VectorXd>& c, double scale) {
  Eigen::MatrixXd V;
  for (int k = 0; k < K; ++k) {
    Eigen::MatrixXd M;
    Eigen::MatrixXi F;
    read_obj(dir / "merge_mean_car_shape" / ("merge_mean_car_model_" + std::to_string(k) + ".obj"), M, F);
    const NpyArray B =
        read_npy(dir / "pca_components" / ("new_merge_" + std::to_string(k) + "_components.npy"));
    if (k == 0) V = Eigen::MatrixXd::Zero(M.rows(), 3);
    for (Eigen::Index i = 0; i < M.rows(); ++i)
      for (int a = 0; a < 3; ++a) {
        double x = M(i, a);
        for (std::size_t j = 0; j < B.shape[0]; ++j) x += c[k](j) * B.values[(j * M.rows() + i) * 3 + a];
        V(i, a) += p(k) * x;
      }
  }
  return V * scale;
}

Eigen::VectorXd random_vector(int n, std::mt19937& rng, double sigma) {
  std::normal_distribution<double> g(0.0, sigma);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = g(rng);
  return v;
}

Eigen::VectorXd softmax_probs(int K, std::mt19937& rng) {
  Eigen::VectorXd p = random_vector(K, rng, 1.0).array().exp();
  return p / p.sum();
}

std::vector<Eigen::VectorXd> split(const ShapeBasis& b, const Eigen::VectorXd& c) {
  std::vector<Eigen::VectorXd> parts;
  for (int k = 0; k < b.num_clusters(); ++k)
    parts.push_back(c.segment(b.component_offset(k), b.components(k)));
  return parts;
}

double relative_error(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1.0, b.cwiseAbs().maxCoeff());
}

}  // namespace

TEST(Runtime, LoadsGsnetRelease) {
  SHAPEKIT_REQUIRE_SHARED();
  const ShapeBasis b = ShapeBasis::load(test::gsnet_dir(), {kGsnetScale});
  EXPECT_EQ(b.num_clusters(), 4);
  EXPECT_EQ(b.num_vertices(), 1352);
  EXPECT_EQ(b.faces().rows(), 2700);
  EXPECT_EQ(b.num_components(), 28);
  EXPECT_EQ(b.components(0), 10);
  EXPECT_EQ(b.components(1), 5);
  EXPECT_EQ(b.components(2), 5);
  EXPECT_EQ(b.components(3), 8);
  const NpyArray m = read_npy(test::gsnet_dir() / "kpts_mapping" / "kpts_mapping.npy");
  ASSERT_EQ(m.dtype, NpyArray::DType::Unicode);
  for (int j = 0; j < 66; ++j) EXPECT_EQ(b.landmark_ids()(j), std::stoi(m.strings[j * m.shape[1] * 2]));
  // The mean shapes in metres: cars 3.4 to 5.6 m long.
  const Eigen::MatrixXd V = b.blend(Eigen::Vector4d(0.25, 0.25, 0.25, 0.25), Eigen::VectorXd::Zero(28));
  const double length = V.col(2).maxCoeff() - V.col(2).minCoeff();
  EXPECT_GT(length, 3.4);
  EXPECT_LT(length, 5.6);
}

TEST(Runtime, BlendOfGsnetReleaseMatchesIndependentComputation) {
  SHAPEKIT_REQUIRE_SHARED();
  const ShapeBasis b = ShapeBasis::load(test::gsnet_dir(), {kGsnetScale});
  std::mt19937 rng(1);
  RowMatrixXd P(3, 4), C(3, 28), out(3, 3 * 1352);
  for (int t = 0; t < 3; ++t) {
    P.row(t) = softmax_probs(4, rng).transpose();
    C.row(t) = random_vector(28, rng, 0.5).transpose();
  }
  b.blend_batch(P, C, out);
  for (int t = 0; t < 3; ++t) {
    const Eigen::VectorXd p = P.row(t).transpose(), c = C.row(t).transpose();
    const Eigen::MatrixXd ref = independent_blend(test::gsnet_dir(), 4, p, split(b, c), kGsnetScale);
    const Eigen::MatrixXd V = b.blend(p, c);
    EXPECT_LT((V - ref).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_EQ((Eigen::Map<const RowMatrixXd>(out.row(t).data(), 1352, 3) - V).cwiseAbs().maxCoeff(), 0.0);
    const Eigen::MatrixXd L = b.landmarks(V);
    for (int j = 0; j < 66; ++j) EXPECT_TRUE(L.row(j) == V.row(b.landmark_ids()(j)));
    EXPECT_LT((b.blend_landmarks(p, c) - L).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Runtime, LoadsOurLayoutAndBlendsIt) {
  SyntheticBundle s;
  const ShapeBasis b = ShapeBasis::load(s.dir.path(), {2.0});
  ASSERT_EQ(b.num_clusters(), 2);
  EXPECT_EQ(b.num_components(), 5);
  EXPECT_EQ(b.component_offset(1), 3);
  EXPECT_EQ(b.landmark_ids()(1), 7);
  EXPECT_EQ(b.wheel_regions().vertices[3], (std::vector<int>{3, 7, 11}));
  std::mt19937 rng(2);
  const Eigen::VectorXd p = softmax_probs(2, rng), c = random_vector(5, rng, 1.0);
  const Eigen::MatrixXd ref = independent_blend(s.dir.path(), 2, p, split(b, c), 2.0);
  EXPECT_LT((b.blend(p, c) - ref).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Runtime, OneMemberClusterWithoutComponentsBlendsToItsMean) {
  SyntheticBundle s;
  s.write_basis(1, Eigen::MatrixXd(0, 3 * s.n));
  const ShapeBasis b = ShapeBasis::load(s.dir.path());
  ASSERT_EQ(b.components(1), 0);
  EXPECT_EQ(b.num_components(), 3);
  std::mt19937 rng(3);
  const Eigen::VectorXd c = random_vector(3, rng, 1.0);
  const Eigen::MatrixXd ref = independent_blend(s.dir.path(), 2, Eigen::Vector2d(0, 1), split(b, c), 1.0);
  EXPECT_LT((b.blend(Eigen::Vector2d(0, 1), c) - ref).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((b.blend(Eigen::Vector2d(0, 1), c) - s.means[1]).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Runtime, BlendRefusesBadInput) {
  SyntheticBundle s;
  const ShapeBasis b = ShapeBasis::load(s.dir.path());
  EXPECT_THROW(b.blend(Eigen::Vector3d(1, 0, 0), Eigen::VectorXd::Zero(5)), Error);
  EXPECT_THROW(b.blend(Eigen::Vector2d(1, 0), Eigen::VectorXd::Zero(4)), Error);
  EXPECT_THROW(b.blend(Eigen::Vector2d(NAN, 0), Eigen::VectorXd::Zero(5)), Error);
  EXPECT_THROW(b.landmarks(Eigen::MatrixXd::Zero(119, 3)), Error);
  RowMatrixXd out(2, 3 * 120);
  EXPECT_THROW(b.blend_batch(RowMatrixXd::Zero(3, 2), RowMatrixXd::Zero(3, 5), out), Error);
}

TEST(Runtime, RefusesInconsistentBundles) {
  {
    SyntheticBundle s;
    expect_refused(s.dir / "nowhere", {"nowhere", "not a folder"});
    expect_refused(s.dir.path(), {"scale"}, {0.0});
    expect_refused(s.dir.path(), {"scale"}, {NAN});
  }
  {
    SyntheticBundle s;
    fs::remove(s.mean_file(0));
    expect_refused(s.dir.path(), {"merge_mean_car_model_0.obj", "missing"});
  }
  {
    SyntheticBundle s;
    fs::remove(s.basis_file(1));
    expect_refused(s.dir.path(), {"new_merge_1_components.npy", "missing"});
  }
  {
    SyntheticBundle s;
    s.write_basis(2, s.bases[1]);
    expect_refused(s.dir.path(), {"merge_mean_car_model_2.obj", "missing"});
  }
  {
    SyntheticBundle s;
    s.write_mean(1, s.means[1].topRows(100));
    expect_refused(s.dir.path(), {"merge_mean_car_model_1.obj", "100 vertices", "120"});
  }
  {
    SyntheticBundle s;
    s.write_basis(1, s.bases[1].leftCols(300));
    expect_refused(s.dir.path(), {"new_merge_1_components.npy", "100 vertices"});
  }
  {
    SyntheticBundle s;
    Eigen::MatrixXd B = s.bases[0];
    B.row(1) *= 1.01;
    s.write_basis(0, B);
    expect_refused(s.dir.path(), {"new_merge_0_components.npy", "not orthonormal"});
  }
  {
    SyntheticBundle s;
    Eigen::MatrixXd B = s.bases[0];
    B.row(2) = (B.row(2) + B.row(0)).normalized();
    s.write_basis(0, B);
    expect_refused(s.dir.path(), {"new_merge_0_components.npy", "not orthonormal"});
  }
  {
    SyntheticBundle s;
    auto lm = s.landmarks;
    lm[5 * 6] = 120;
    s.write_landmarks(lm, {66, 3, 2});
    expect_refused(s.dir.path(), {"kpts_mapping.npy", "keypoint 5", "vertex 120", "outside"});
    lm[5 * 6] = -1;
    s.write_landmarks(lm, {66, 3, 2});
    expect_refused(s.dir.path(), {"kpts_mapping.npy", "keypoint 5", "outside"});
  }
  {
    SyntheticBundle s;
    s.write_landmarks(std::vector<double>(65 * 3 * 2, 1.0), {65, 3, 2});
    expect_refused(s.dir.path(), {"kpts_mapping.npy", "(66, T, 2)"});
  }
  {
    SyntheticBundle s;
    fs::remove(s.landmark_file());
    expect_refused(s.dir.path(), {"kpts_mapping.npy", "missing"});
  }
  {  // a cluster's files past the last complete cluster are an error, not ignored (issue #18 §1.8)
    SyntheticBundle s;
    s.write_basis(7, s.bases[1]);
    expect_refused(s.dir.path(), {"new_merge_7_components.npy", "belongs to cluster 7", "clusters end at"});
  }
  {
    SyntheticBundle s;
    s.write_mean(9, s.means[0]);
    expect_refused(s.dir.path(), {"merge_mean_car_model_9.obj", "belongs to cluster 9"});
  }
  {  // a landmark table of strings that are not numbers (GSNet's '<U4' layout, corrupt) names its file
    SyntheticBundle s;
    NpyArray a;
    a.dtype = NpyArray::DType::Unicode;
    a.shape = {66, 1, 2};
    a.strings.assign(132, "x7");
    write_npy(s.landmark_file(), a);
    expect_refused(s.dir.path(), {"kpts_mapping.npy", "'x7' is not a number"});
  }
  {
    SyntheticBundle s;
    WheelRegions w;
    w.num_vertices = 120;
    for (int i = 0; i < 4; ++i) w.vertices[i] = {i};
    w.vertices[2] = {130};
    write_wheel_regions(s.dir / "wheels.json", w);
    expect_refused(s.dir.path(), {"wheels.json", "right_rear", "vertex 130"});
    w.vertices[2] = {};
    write_wheel_regions(s.dir / "wheels.json", w);
    expect_refused(s.dir.path(), {"wheels.json", "no vertices"});
    w.vertices[2] = {1};
    w.num_vertices = 1352;
    write_wheel_regions(s.dir / "wheels.json", w);
    expect_refused(s.dir.path(), {"wheels.json", "1352"});
    write_text_atomically(s.dir / "wheels.json", "{\"wheels\": ");
    expect_refused(s.dir.path(), {"wheels.json", "JSON"});
  }
}

TEST(Runtime, BlendJacobianMatchesFiniteDifferences) {
  SyntheticBundle s;
  const ShapeBasis b = ShapeBasis::load(s.dir.path(), {1.5});
  std::mt19937 rng(3);
  const Eigen::VectorXd p = softmax_probs(2, rng), c = random_vector(5, rng, 1.0);
  const BlendJacobian J = b.blend_jacobian(p, c);
  auto vec = [](const Eigen::MatrixXd& V) {
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(RowMatrixXd(V).data(), V.size()));
  };
  const double h = 1e-6;
  for (int k = 0; k < 2; ++k) {
    Eigen::VectorXd dp = Eigen::VectorXd::Zero(2);
    dp(k) = h;
    const Eigen::VectorXd fd = (vec(b.blend(p + dp, c)) - vec(b.blend(p - dp, c))) / (2 * h);
    EXPECT_LT(relative_error(J.d_probs.col(k), fd), 1e-8);
  }
  for (int j = 0; j < 5; ++j) {
    Eigen::VectorXd dc = Eigen::VectorXd::Zero(5);
    dc(j) = h;
    const Eigen::VectorXd fd = (vec(b.blend(p, c + dc)) - vec(b.blend(p, c - dc))) / (2 * h);
    EXPECT_LT(relative_error(J.d_coeffs.col(j), fd), 1e-8);
  }
  const BlendJacobian LJ = b.landmark_jacobian(p, c);
  for (int j = 0; j < 66; ++j) {
    const int v = b.landmark_ids()(j);
    EXPECT_LT((LJ.d_coeffs.middleRows(3 * j, 3) - J.d_coeffs.middleRows(3 * v, 3)).cwiseAbs().maxCoeff(),
              1e-15);
    EXPECT_LT((LJ.d_probs.middleRows(3 * j, 3) - J.d_probs.middleRows(3 * v, 3)).cwiseAbs().maxCoeff(),
              1e-15);
  }
}

TEST(Runtime, ProjectionFollowsTheReadmeConvention) {
  // R = Rz(yaw)·Ry(pitch)·Rx(roll), p_cam = R·diag(−1,−1,1)·p + t, (u, v) = (fx X/Z + cx, fy Y/Z + cy),
  // written out here independently of libshape.
  const double roll = 0.3, pitch = -0.2, yaw = 1.1;
  Eigen::Matrix3d Rx, Ry, Rz;
  Rx << 1, 0, 0, 0, std::cos(roll), -std::sin(roll), 0, std::sin(roll), std::cos(roll);
  Ry << std::cos(pitch), 0, std::sin(pitch), 0, 1, 0, -std::sin(pitch), 0, std::cos(pitch);
  Rz << std::cos(yaw), -std::sin(yaw), 0, std::sin(yaw), std::cos(yaw), 0, 0, 0, 1;
  const Eigen::Vector3d t(1.5, 1.2, 12.0);
  const Intrinsics K = apollo_intrinsics();
  RowMatrixXd pts(2, 9), poses(2, 6), uv(2, 6);
  pts << 0.5, -0.3, 2.0, -0.8, 0.6, -1.9, 0.1, 0.2, 0.3, 0, 0, 0, 1, 1, 1, -1, 0.5, 0.25;
  poses << roll, pitch, yaw, t.x(), t.y(), t.z(), 0, 0, 0, 0, 0, 5;
  project_batch(pts, poses, K, uv);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d p(pts(0, 3 * i), pts(0, 3 * i + 1), pts(0, 3 * i + 2));
    const Eigen::Vector3d q = Rz * Ry * Rx * Eigen::Vector3d(-p.x(), -p.y(), p.z()) + t;
    EXPECT_NEAR(uv(0, 2 * i), K.fx * q.x() / q.z() + K.cx, 1e-9);
    EXPECT_NEAR(uv(0, 2 * i + 1), K.fy * q.y() / q.z() + K.cy, 1e-9);
  }
  // Identity pose: x and y flip, so a point at +x lands left of the principal point.
  EXPECT_NEAR(uv(1, 2), K.fx * -1.0 / 6.0 + K.cx, 1e-9);
  EXPECT_NEAR(uv(1, 3), K.fy * -1.0 / 6.0 + K.cy, 1e-9);
}

TEST(Runtime, GsnetLandmarksReprojectOntoAnnotatedKeypoints) {
  SHAPEKIT_REQUIRE_SHARED();
  const ShapeBasis b = ShapeBasis::load(test::gsnet_dir(), {kGsnetScale});
  const Intrinsics K = read_camera_intrinsics(test::apollo_dir() / "camera_intrinsic.json");
  const KeypointAnnotations ann = read_keypoint_annotations(
      test::apollo_dir() / "keypoints_vote.json", read_car_models(test::apollo_dir() / "car_models.csv"), K);
  std::vector<double> errors;
  int cars = 0;
  for (const CarAnnotation& a : ann.cars) {
    if (cars == 30) break;
    const Eigen::MatrixXd K66 = a.keypoints;
    if ((K66.col(2).array() > 0).count() < 10 || a.pose.t.z() < 2) continue;
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    read_obj(test::gsnet_dir() / "car_deform_result" / (std::to_string(a.model_id) + ".obj"), V, F);
    const Eigen::MatrixXd L = b.landmarks(V * kGsnetScale);
    const Eigen::MatrixXd uv = project_posed(L, a.pose, K).leftCols(2);
    double sum = 0;
    for (int k = 0; k < 66; ++k)
      if (K66(k, 2) > 0) {
        const double e = (uv.row(k) - K66.row(k).head<2>()).norm();
        errors.push_back(e);
        sum += e * e;
      }
    EXPECT_NEAR(reprojection_loss(uv, K66), sum, 1e-6 * sum);
    ++cars;
  }
  ASSERT_EQ(cars, 30);
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  // The README measures a median of about 8 px under this convention (about 87 px without the flip).
  EXPECT_LT(errors[errors.size() / 2], 20.0);
}

TEST(Runtime, ReprojectionLossCountsOnlyVisibleKeypoints) {
  Eigen::MatrixXd uv(3, 2), kp(3, 3);
  uv << 10, 20, 30, 40, NAN, NAN;
  kp << 13, 24, 2, 0, 0, 0, 5, 5, 0;
  EXPECT_DOUBLE_EQ(reprojection_loss(uv, kp), 25.0);
  kp(2, 2) = 2;
  EXPECT_THROW(reprojection_loss(uv, kp), Error);
  EXPECT_THROW(reprojection_loss(uv, kp.leftCols(2)), Error);
}

TEST(Runtime, ProjectionJacobianMatchesFiniteDifferences) {
  const Intrinsics K = apollo_intrinsics();
  const CarPose pose = CarPose::from_array({0.05, -0.4, 0.7, -2.0, 1.1, 9.0});
  Eigen::MatrixXd P(4, 3);
  P << 0.9, 0.5, 2.1, -0.8, -0.6, -1.7, 0.0, 0.3, 0.2, 0.4, -0.7, 1.0;
  const ProjectionJacobian J = project_with_jacobian(P, pose, K);
  auto uv_of = [&](const Eigen::MatrixXd& Q, const CarPose& c) {
    const Eigen::MatrixXd uv = project_posed(Q, c, K).leftCols(2);
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(RowMatrixXd(uv).data(), uv.size()));
  };
  const double h = 1e-6;
  for (int a = 0; a < 3; ++a) {
    CarPose lo = pose, hi = pose;
    lo.t(a) -= h;
    hi.t(a) += h;
    EXPECT_LT(relative_error(J.d_translation.col(a), (uv_of(P, hi) - uv_of(P, lo)) / (2 * h)), 1e-6);
    double* angle_lo[3] = {&lo.roll, &lo.pitch, &lo.yaw};
    double* angle_hi[3] = {&hi.roll, &hi.pitch, &hi.yaw};
    lo = pose;
    hi = pose;
    *angle_lo[a] -= h;
    *angle_hi[a] += h;
    EXPECT_LT(relative_error(J.d_rotation.col(a), (uv_of(P, hi) - uv_of(P, lo)) / (2 * h)), 1e-6);
  }
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a < 3; ++a) {
      Eigen::MatrixXd lo = P, hi = P;
      lo(i, a) -= h;
      hi(i, a) += h;
      const Eigen::VectorXd fd = (uv_of(hi, pose) - uv_of(lo, pose)) / (2 * h);
      EXPECT_LT(relative_error(J.d_points.block(2 * i, a, 2, 1), fd.segment(2 * i, 2)), 1e-6);
      EXPECT_LT(fd.norm() - fd.segment(2 * i, 2).norm(), 1e-9);  // other points do not move
    }
  const CarPose behind = CarPose::from_array({0, 0, 0, 0, 0, 1.0});
  EXPECT_THROW(project_with_jacobian(P, behind, K), Error);
}

namespace {

void expect_reprojection_gradient_matches_finite_differences(const ShapeBasis& b) {
  std::mt19937 rng(4);
  const Eigen::VectorXd p = softmax_probs(2, rng), c = random_vector(5, rng, 1.0);
  const CarPose pose = CarPose::from_array({0.1, 0.9, -0.3, 0.5, 1.0, 8.0});
  const Intrinsics K = apollo_intrinsics();
  // Keypoints near the true projection, every third one unlabelled.
  const Eigen::MatrixXd uv = project_posed(b.blend_landmarks(p, c), pose, K).leftCols(2);
  Eigen::MatrixXd kp(66, 3);
  for (int j = 0; j < 66; ++j)
    kp.row(j) << uv(j, 0) + 5.0 * std::sin(j), uv(j, 1) + 7.0 * std::cos(j), j % 3 ? 2.0 : 0.0;
  const ReprojectionGradient g = reprojection_gradient(b, p, c, pose, K, kp);
  EXPECT_EQ(g.visible, 44);
  auto loss = [&](const Eigen::VectorXd& pp, const Eigen::VectorXd& cc, const CarPose& q) {
    return reprojection_loss(project_posed(b.blend_landmarks(pp, cc), q, K).leftCols(2), kp);
  };
  EXPECT_NEAR(g.loss, loss(p, c, pose), 1e-9 * g.loss);
  const double h = 1e-6;
  for (int j = 0; j < 5; ++j) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(5);
    d(j) = h;
    EXPECT_NEAR(g.d_coeffs(j), (loss(p, c + d, pose) - loss(p, c - d, pose)) / (2 * h),
                1e-5 * g.d_coeffs.norm());
  }
  for (int k = 0; k < 2; ++k) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(2);
    d(k) = h;
    EXPECT_NEAR(g.d_probs(k), (loss(p + d, c, pose) - loss(p - d, c, pose)) / (2 * h),
                1e-5 * g.d_probs.norm());
  }
  for (int a = 0; a < 3; ++a) {
    CarPose lo = pose, hi = pose;
    lo.t(a) -= h;
    hi.t(a) += h;
    EXPECT_NEAR(g.d_translation(a), (loss(p, c, hi) - loss(p, c, lo)) / (2 * h),
                1e-5 * g.d_translation.norm());
    lo = pose;
    hi = pose;
    double* alo[3] = {&lo.roll, &lo.pitch, &lo.yaw};
    double* ahi[3] = {&hi.roll, &hi.pitch, &hi.yaw};
    *alo[a] -= h;
    *ahi[a] += h;
    EXPECT_NEAR(g.d_rotation(a), (loss(p, c, hi) - loss(p, c, lo)) / (2 * h), 1e-5 * g.d_rotation.norm());
  }
}

}  // namespace

TEST(Runtime, ReprojectionGradientMatchesFiniteDifferences) {
  SyntheticBundle s;
  expect_reprojection_gradient_matches_finite_differences(ShapeBasis::load(s.dir.path(), {0.3}));
  s.write_surface_points(s.surface_points());
  expect_reprojection_gradient_matches_finite_differences(
      ShapeBasis::load(s.dir.path(), {0.3, LandmarkKind::SurfacePoint}));
}

// Surface-point landmarks: L·V against the points computed from the file by hand, the landmark blend and its
// Jacobian against the dense mesh's, the backward pass as the transpose, and the bundles refused.
TEST(Runtime, SurfacePointLandmarksAreAFixedLinearMap) {
  SyntheticBundle s;
  const SurfacePointsRecord rec = s.surface_points();
  s.write_surface_points(rec);
  const ShapeBasis vb = ShapeBasis::load(s.dir.path(), {0.3});
  EXPECT_EQ(vb.landmark_kind(), LandmarkKind::Vertex);
  EXPECT_TRUE(vb.surface_points().empty());
  const ShapeBasis b = ShapeBasis::load(s.dir.path(), {0.3, LandmarkKind::SurfacePoint});
  EXPECT_EQ(b.landmark_kind(), LandmarkKind::SurfacePoint);
  ASSERT_EQ(b.surface_points().size(), 66u);
  EXPECT_EQ(b.landmark_ids(), vb.landmark_ids());  // the table is unchanged
  std::mt19937 rng(11);
  const Eigen::VectorXd p = softmax_probs(2, rng), c = random_vector(5, rng, 1.0);
  const Eigen::MatrixXd V = b.blend(p, c), L = b.landmarks(V);
  for (int j = 0; j < 66; ++j) {
    const SurfacePoint& q = rec.points[j];
    const Eigen::RowVector3d want = q.weights[0] * V.row(q.vertices[0]) +
                                    q.weights[1] * V.row(q.vertices[1]) + q.weights[2] * V.row(q.vertices[2]);
    EXPECT_LT((L.row(j) - want).norm(), 1e-12) << j;
    EXPECT_LT((vb.landmarks(V).row(j) - V.row(vb.landmark_ids()(j))).norm(), 1e-15) << j;
  }
  EXPECT_LT(relative_error(b.blend_landmarks(p, c), L), 1e-12);
  // The landmark Jacobian is the blend Jacobian mapped by L ⊗ I₃.
  const BlendJacobian J = b.blend_jacobian(p, c), LJ = b.landmark_jacobian(p, c);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(198, 3 * SyntheticBundle::n);
  for (int j = 0; j < 66; ++j)
    for (LandmarkMap::InnerIterator it(b.landmark_map(), j); it; ++it)
      for (int a = 0; a < 3; ++a) P(3 * j + a, 3 * it.col() + a) = it.value();
  EXPECT_LT(relative_error(LJ.d_coeffs, P * J.d_coeffs), 1e-12);
  EXPECT_LT(relative_error(LJ.d_probs, P * J.d_probs), 1e-12);
  // landmarks_backward_batch is the transpose of landmarks_batch: <g, L v> = <Lᵀ g, v>.
  RowMatrixXd g(1, 198), dv(1, 3 * SyntheticBundle::n), lv(1, 198);
  for (int i = 0; i < 198; ++i) g(0, i) = std::sin(1.7 * i);
  RowMatrixXd v(1, 3 * SyntheticBundle::n);
  for (int i = 0; i < SyntheticBundle::n; ++i)
    for (int a = 0; a < 3; ++a) v(0, 3 * i + a) = V(i, a);
  b.landmarks_batch(v, lv);
  b.landmarks_backward_batch(g, dv);
  EXPECT_NEAR((g.array() * lv.array()).sum(), (dv.array() * v.array()).sum(),
              1e-9 * std::abs((g.array() * lv.array()).sum()));

  SurfacePointsRecord bad = rec;
  bad.landmark_vertices[3] += 1;
  s.write_surface_points(bad);
  expect_refused(s.dir.path(), {"surface_points.json", "keypoint 3 was refined from vertex"},
                 {0.3, LandmarkKind::SurfacePoint});
  bad = rec;
  bad.points[4].vertices[1] = bad.points[4].vertices[0];
  s.write_surface_points(bad);
  expect_refused(s.dir.path(), {"surface_points.json", "keypoint 4's point is not on a face"},
                 {0.3, LandmarkKind::SurfacePoint});
  bad = rec;
  bad.points[5].weights = {0.5, 0.5, 0.5};
  s.write_surface_points(bad);
  expect_refused(s.dir.path(), {"surface_points.json", "weights sum"}, {0.3, LandmarkKind::SurfacePoint});
  bad = rec;
  bad.vertex_count = 7;
  s.write_surface_points(bad);
  expect_refused(s.dir.path(), {"surface_points.json", "made for 7 vertices"},
                 {0.3, LandmarkKind::SurfacePoint});
  fs::remove(s.dir / "kpts_mapping" / "surface_points.json");
  expect_refused(s.dir.path(), {"surface_points.json", "missing"}, {0.3, LandmarkKind::SurfacePoint});
  EXPECT_NO_THROW(ShapeBasis::load(s.dir.path(), {0.3}));
}

TEST(Runtime, PlaneDistanceAndItsGradient) {
  Eigen::Matrix<double, 4, 3> P;
  P << 0, 0, 0, 4, 0, 0, 0, 3, 0, 1, 1, -2;
  const PlaneDistance r = plane_distance(P);
  EXPECT_DOUBLE_EQ(r.distance, 2.0);
  P << 0.3, -0.2, 0.1, 4.1, 0.4, 0.2, -0.5, 3.3, 0.6, 1.2, 0.9, -2.0;
  const PlaneDistance g = plane_distance(P);
  const double h = 1e-6;
  for (int i = 0; i < 4; ++i)
    for (int a = 0; a < 3; ++a) {
      Eigen::Matrix<double, 4, 3> lo = P, hi = P;
      lo(i, a) -= h;
      hi(i, a) += h;
      EXPECT_NEAR(g.gradient(i, a), (plane_distance(hi).distance - plane_distance(lo).distance) / (2 * h),
                  1e-8);
    }
  P << 0, 0, 0, 1, 1, 1, 2, 2, 2, 0, 0, 5;
  EXPECT_THROW(plane_distance(P), Error);
}

TEST(Runtime, WheelRegionsOfGsnetReleaseAreNearlyCoplanar) {
  SHAPEKIT_REQUIRE_SHARED();
  const ShapeBasis b = ShapeBasis::load(test::gsnet_dir(), {kGsnetScale});
  const WheelRegions& w = b.wheel_regions();
  EXPECT_GT(w.radius, 0.25);
  EXPECT_LT(w.radius, 0.45);
  for (int k = 0; k < 4; ++k) {
    Eigen::VectorXd p = Eigen::VectorXd::Zero(4);
    p(k) = 1;
    const Eigen::MatrixXd V = b.blend(p, Eigen::VectorXd::Zero(28));
    const Eigen::Matrix<double, 4, 3> C = wheel_centroids(V, w);
    // Left wheels at −x, right at +x, front at +z; the wheels touch a common plane within 3 cm.
    EXPECT_LT(C(0, 0), -0.5);
    EXPECT_LT(C(1, 0), -0.5);
    EXPECT_GT(C(2, 0), 0.5);
    EXPECT_GT(C(3, 0), 0.5);
    EXPECT_GT(C(0, 2), 0.8);
    EXPECT_LT(C(1, 2), -0.8);
    EXPECT_LT(wheel_plane_distance(V, w).distance, 0.03) << "cluster " << k;
  }
  // The record round-trips through wheels.json.
  test::TempDir dir;
  write_wheel_regions(dir / "wheels.json", w);
  const WheelRegions r = read_wheel_regions(dir / "wheels.json", 1352);
  EXPECT_EQ(r.vertices, w.vertices);
  EXPECT_DOUBLE_EQ(r.radius, w.radius);
}
