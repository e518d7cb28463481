// Landmark voting: ApolloCar3D's projection convention, the z-buffer visibility test, voting with a known
// answer in both directions, tie-breaking, the kpts_mapping.npy table, bad input through the CLI, and the
// landmarks' surface points (the fit against a brute-force search, the sparse landmark map).
#include <cmath>
#include <fstream>

#include <omp.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/io/annotations.h"
#include "libshape/io/car_models.h"
#include "libshape/io/npy.h"
#include "libshape/io/write_mesh.h"
#include "libshape/landmarks/car_meshes.h"
#include "libshape/landmarks/image_split.h"
#include "libshape/landmarks/kpts_mapping.h"
#include "libshape/landmarks/landmark_error.h"
#include "libshape/landmarks/landmark_map.h"
#include "libshape/landmarks/surface_points.h"
#include "libshape/landmarks/visible_vertices.h"
#include "libshape/landmarks/vote_landmarks.h"
#include "libshape/render/pose_projection.h"
#include "tests/test_support.h"

using namespace shape;

namespace {

// A closed latitude-longitude sphere of radius r: poles on ±y, `rings` latitude rows, `segments` columns.
void uv_sphere(int rings, int segments, double r, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  const double pi = 3.14159265358979323846;
  V.resize(2 + (rings - 1) * segments, 3);
  V.row(0) << 0, r, 0;
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = pi * i / rings, ph = 2 * pi * (j + 0.37) / segments;
      V.row(1 + (i - 1) * segments + j) << r * std::sin(th) * std::cos(ph), r * std::cos(th),
          r * std::sin(th) * std::sin(ph);
    }
  const int south = static_cast<int>(V.rows()) - 1;
  V.row(south) << 0, -r, 0;
  std::vector<Eigen::Vector3i> f;
  auto at = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) f.emplace_back(0, at(1, j + 1), at(1, j));
  for (int i = 1; i < rings - 1; ++i)
    for (int j = 0; j < segments; ++j) {
      f.emplace_back(at(i, j), at(i, j + 1), at(i + 1, j + 1));
      f.emplace_back(at(i, j), at(i + 1, j + 1), at(i + 1, j));
    }
  for (int j = 0; j < segments; ++j) f.emplace_back(south, at(rings - 1, j), at(rings - 1, j + 1));
  F.resize(f.size(), 3);
  for (size_t i = 0; i < f.size(); ++i) F.row(i) = f[i].transpose();
}

Intrinsics camera() {
  Intrinsics K;
  K.fx = K.fy = 800;
  K.cx = 320;
  K.cy = 240;
  K.width = 640;
  K.height = 480;
  return K;
}

CarMeshes sphere_meshes() {
  CarMeshes m;
  uv_sphere(12, 24, 1.0, m.by_model[0].V, m.by_model[0].F);
  m.vertex_count = static_cast<int>(m.by_model[0].V.rows());
  return m;
}

CarAnnotation car_at(long long id, double tx, double yaw) {
  CarAnnotation c;
  c.id = id;
  c.image_id = id;
  c.model_id = 0;
  c.keypoints.setZero();
  c.bbox = {0, 0, 200, 200};
  c.pose = CarPose::from_array({0.0, 0.0, yaw, tx, 0.0, 6.0});
  return c;
}

// Labels keypoint k of `car` at vertex v's projection, shifted by (du, 0) pixels.
void label_at_vertex(CarAnnotation& car, int k, const CarMeshes& m, int v, double du = 0) {
  const Eigen::MatrixXd p = project_posed(m.by_model.at(0).V.row(v), car.pose, camera());
  car.keypoints.row(k) << p(0, 0) + du, p(0, 1), 2;
}

// Vertices of the sphere that the camera sees in `car`'s pose, and ones it does not (ones facing away).
std::vector<int> vertices_with_visibility(const CarMeshes& m, const CarAnnotation& car, bool want_visible) {
  const CarMesh& mesh = m.by_model.at(0);
  const Eigen::MatrixXd C = pose_to_camera(mesh.V, car.pose);
  std::vector<int> out;
  for (int i = 0; i < mesh.V.rows(); ++i) {
    // On a sphere a point faces the camera when its outward normal points towards the eye.
    const Eigen::Vector3d n = C.row(i).transpose() - car.pose.t;
    const double facing = -n.dot(C.row(i).transpose().normalized());
    if (want_visible ? facing > 0.3 : facing < -0.3) out.push_back(i);
  }
  return out;
}

}  // namespace

TEST(PoseProjection, RotationIsRzRyRx) {
  const double roll = 0.3, pitch = -0.7, yaw = 2.1;
  const Eigen::Matrix3d expected =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  EXPECT_LT((pose_rotation(roll, pitch, yaw) - expected).norm(), 1e-12);
}

TEST(PoseProjection, ModelXYAreNegatedThenPinhole) {
  Intrinsics K = camera();
  Eigen::MatrixXd p(2, 3);
  p << 1, 2, 3, 0, 0, -20;
  const Eigen::MatrixXd P = project_posed(p, CarPose::from_array({0, 0, 0, 0.5, 0, 10}), K);
  EXPECT_NEAR(P(0, 0), 800 * (-1 + 0.5) / 13.0 + 320, 1e-9);
  EXPECT_NEAR(P(0, 1), 800 * -2 / 13.0 + 240, 1e-9);
  EXPECT_NEAR(P(0, 2), 13, 1e-12);
  EXPECT_TRUE(std::isnan(P(1, 0)));  // behind the camera
  EXPECT_LE(P(1, 2), 0);
  K.fx = 0;
  EXPECT_THROW(project_posed(p, CarPose{}, K), Error);
  EXPECT_THROW(CarPose::from_array({0, 0, NAN, 0, 0, 1}), Error);
}

// The README's check: GSNet's own landmark table on GSNet's meshes reprojects with a median of about 8 px
// under the convention, and far worse without the x/y flip.
TEST(PoseProjection, GsnetTableReprojectsOnSharedData) {
  SHAPEKIT_REQUIRE_SHARED();
  const auto models = read_car_models(test::apollo_dir() / "car_models.csv");
  const Intrinsics K = read_camera_intrinsics(test::apollo_dir() / "camera_intrinsic.json");
  const auto ann = read_keypoint_annotations(test::apollo_dir() / "keypoints_vote.json", models, K);
  std::set<int> ids;
  for (const auto& c : ann.cars) ids.insert(c.model_id);
  CarMeshes meshes = load_car_meshes(test::gsnet_dir() / "car_deform_result", models, ids, 1 / 0.35);
  ASSERT_EQ(meshes.vertex_count, 1352);
  const auto table =
      kpts_mapping_landmarks(read_kpts_mapping(test::gsnet_dir() / "kpts_mapping" / "kpts_mapping.npy"));
  const LandmarkError e = landmark_reprojection_error(table, meshes, ann.cars, K);
  EXPECT_EQ(e.cars, 1403);
  EXPECT_GT(e.median_px, 1.0);
  EXPECT_LT(e.median_px, 15.0);
  for (auto& [id, mesh] : meshes.by_model) mesh.V.leftCols(2) *= -1;  // undo the flip the convention applies
  EXPECT_GT(landmark_reprojection_error(table, meshes, ann.cars, K).median_px, 40.0);
}

TEST(VisibleVertices, NearTriangleHidesFarOne) {
  Eigen::MatrixXd P(6, 3);
  P << 10, 10, 1, 90, 10, 1, 50, 90, 1,  // near triangle
      40, 30, 2, 60, 30, 2, 50, 50, 2;   // far triangle, inside the near one on screen
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 3, 4, 5;
  const auto vis = visible_vertices(P, F, 100, 100, 0.05);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(vis[i]) << i;
  for (int i = 3; i < 6; ++i) EXPECT_FALSE(vis[i]) << i;
  // Beyond the tolerance only: a tolerance past the gap makes the far triangle count as visible.
  EXPECT_TRUE(visible_vertices(P, F, 100, 100, 1.5)[3]);
  // Outside the image is not visible.
  P(0, 0) = -5;
  EXPECT_FALSE(visible_vertices(P, F, 100, 100, 0.05)[0]);
  EXPECT_THROW(visible_vertices(P, F, 0, 100, 0.05), Error);
}

TEST(VoteLandmarks, KeypointsFindTheirVertices) {
  const CarMeshes m = sphere_meshes();
  std::vector<CarAnnotation> cars;
  std::vector<int> targets;
  for (int c = 0; c < 5; ++c) {
    CarAnnotation car = car_at(c, 0.2 * (c - 2), 0.1 * c);
    const auto front = vertices_with_visibility(m, car, true);
    ASSERT_GE(front.size(), 3u);
    if (c == 0) targets = {front[0], front[front.size() / 2], front.back()};
    for (int k = 0; k < 3; ++k) label_at_vertex(car, k, m, targets[k], 0.3);
    cars.push_back(car);
  }
  // Labelled in car 0 only: one vote, from one car.
  label_at_vertex(cars[0], 10, m, vertices_with_visibility(m, cars[0], true)[1]);
  for (VoteDirection dir : {VoteDirection::KeypointToVertex, VoteDirection::VertexToKeypoint}) {
    VoteOptions o;
    o.direction = dir;
    const LandmarkVote v = vote_landmarks(m, cars, camera(), o);
    ASSERT_EQ(v.keypoints.size(), 66u);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(v.keypoints[k].landmark(), targets[k]) << k;
      EXPECT_EQ(v.keypoints[k].cars_voting, 5);
      EXPECT_EQ(v.keypoints[k].cars_labelled, 5);
    }
    EXPECT_EQ(v.keypoints[10].cars_voting, 1);
    EXPECT_EQ(v.keypoints[5].landmark(), -1);
    EXPECT_EQ(v.keypoints[5].cars_labelled, 0);
    if (dir == VoteDirection::KeypointToVertex) {
      EXPECT_EQ(v.keypoints[0].candidates.size(), 1u);
      EXPECT_EQ(v.keypoints[0].candidates[0].votes, 5);
      EXPECT_EQ(v.keypoints[0].margin(), 5);
    } else {
      EXPECT_GT(v.keypoints[0].candidates.size(), 1u);  // every visible vertex votes somewhere
    }
    EXPECT_LT(v.vertices_visible, v.vertices_projected);
    const LandmarkError e = landmark_reprojection_error(landmark_vertices(v), m, cars, camera());
    EXPECT_NEAR(e.median_px, 0.3, 1e-6);
  }
}

TEST(VoteLandmarks, VertexDirectionCountsEveryVisibleVertexOnce) {
  const CarMeshes m = sphere_meshes();
  CarAnnotation car = car_at(0, 0, 0);
  const auto front = vertices_with_visibility(m, car, true);
  label_at_vertex(car, 0, m, front[0], 0.2);
  label_at_vertex(car, 1, m, front.back(), 0.2);
  VoteOptions o;
  o.direction = VoteDirection::VertexToKeypoint;
  o.top = 100000;
  const LandmarkVote v = vote_landmarks(m, {car}, camera(), o);
  long long total = 0;
  for (const auto& k : v.keypoints)
    for (const auto& c : k.candidates) total += c.votes;
  EXPECT_EQ(total, v.vertices_visible);
  EXPECT_EQ(v.keypoints[0].landmark(), front[0]);  // one vote each: the nearest wins the tie
}

TEST(VoteLandmarks, OnlyVisibleVerticesVote) {
  const CarMeshes m = sphere_meshes();
  CarAnnotation car = car_at(0, 0, 0.4);
  const auto back = vertices_with_visibility(m, car, false);
  ASSERT_FALSE(back.empty());
  const CarMesh& mesh = m.by_model.at(0);
  int hidden = back[0];
  for (int b : back)  // the hidden vertex farthest off-centre, whose projection no visible vertex shares
    if (std::abs(mesh.V(b, 0)) > std::abs(mesh.V(hidden, 0))) hidden = b;
  label_at_vertex(car, 0, m, hidden);
  VoteOptions o;
  o.visibility = false;
  EXPECT_EQ(vote_landmarks(m, {car}, camera(), o).keypoints[0].landmark(), hidden);
  o.visibility = true;
  const int chosen = vote_landmarks(m, {car}, camera(), o).keypoints[0].landmark();
  EXPECT_NE(chosen, hidden);
  EXPECT_GE(chosen, 0);
  const auto vis =
      visible_vertices(project_posed(mesh.V, car.pose, camera()), mesh.F, 640, 480, o.depth_tolerance);
  EXPECT_TRUE(vis[chosen]);
  EXPECT_FALSE(vis[hidden]);
}

TEST(VoteLandmarks, TiesGoToTheSmallerDistanceThenTheLowerId) {
  const CarMeshes m = sphere_meshes();
  CarAnnotation a = car_at(0, 0, 0), b = car_at(1, 0, 0);
  const auto front = vertices_with_visibility(m, a, true);
  const int lo = std::min(front[0], front[1]), hi = std::max(front[0], front[1]);
  label_at_vertex(a, 0, m, lo, 0.4);
  label_at_vertex(b, 0, m, hi, 0.1);
  LandmarkVote v = vote_landmarks(m, {a, b}, camera());
  ASSERT_EQ(v.keypoints[0].candidates.size(), 2u);
  EXPECT_EQ(v.keypoints[0].landmark(), hi);  // 1 : 1 votes, 0.1 px beats 0.4 px
  EXPECT_EQ(v.keypoints[0].margin(), 0);
  label_at_vertex(a, 0, m, lo);
  label_at_vertex(b, 0, m, hi);
  v = vote_landmarks(m, {a, b}, camera());
  EXPECT_EQ(v.keypoints[0].landmark(), lo);  // equal votes and distances
}

TEST(VoteLandmarks, SameResultForAnyThreadCount) {
  const CarMeshes m = sphere_meshes();
  std::vector<CarAnnotation> cars;
  for (int c = 0; c < 40; ++c) {
    CarAnnotation car = car_at(c, 0.05 * (c % 7) - 0.15, 0.13 * c);
    const auto front = vertices_with_visibility(m, car, true);
    for (int k = 0; k < 66; ++k)
      label_at_vertex(car, k, m, front[(k * 7 + c) % front.size()], 0.01 * (c % 5));
    cars.push_back(car);
  }
  VoteOptions o;
  o.direction = VoteDirection::VertexToKeypoint;  // many ballots per keypoint: sums depend on merge order
  omp_set_num_threads(1);
  const LandmarkVote one = vote_landmarks(m, cars, camera(), o);
  omp_set_num_threads(2);
  const LandmarkVote two = vote_landmarks(m, cars, camera(), o);
  for (int k = 0; k < 66; ++k) {
    ASSERT_EQ(one.keypoints[k].candidates.size(), two.keypoints[k].candidates.size());
    for (size_t i = 0; i < one.keypoints[k].candidates.size(); ++i) {
      EXPECT_EQ(one.keypoints[k].candidates[i].vertex, two.keypoints[k].candidates[i].vertex);
      EXPECT_EQ(one.keypoints[k].candidates[i].distance_px, two.keypoints[k].candidates[i].distance_px);
    }
  }
}

TEST(VoteLandmarks, RefusesCarsItCannotProject) {
  const CarMeshes m = sphere_meshes();
  CarAnnotation behind = car_at(0, 0, 0);
  behind.pose.t.z() = 0.5;  // the camera sits inside the unit sphere
  EXPECT_THROW(vote_landmarks(m, {behind}, camera()), Error);
  CarAnnotation other = car_at(1, 0, 0);
  other.model_id = 3;
  EXPECT_THROW(vote_landmarks(m, {other}, camera()), Error);
  InputIssues issues;
  const auto kept = select_drawable_cars({behind, other, car_at(2, 0, 0)}, m, "meshes", issues);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].id, 2);
  EXPECT_EQ(issues.counts.at("behind the camera"), 1);
  EXPECT_EQ(issues.counts.at("missing mesh"), 1);
}

TEST(KptsMapping, WritesInt64TableAndReadsItBack) {
  LandmarkVote v;
  v.keypoints.resize(66);
  for (int k = 0; k < 66; ++k) v.keypoints[k].candidates = {{k, 9, 0}, {100 + k, 4, 0}};
  test::TempDir dir;
  const auto p = dir / "kpts_mapping" / "kpts_mapping.npy";
  write_kpts_mapping(p, v, 10);
  const NpyArray a = read_npy(p);
  EXPECT_EQ(a.dtype, NpyArray::DType::Int64);
  EXPECT_EQ(a.shape, (std::vector<size_t>{66, 10, 2}));
  EXPECT_EQ(a.number(2 * 10 * 5 + 2), 105);  // [5, 1, 0]
  EXPECT_EQ(a.number(2 * 10 * 5 + 4), -1);   // [5, 2, 0]: padding
  const auto t = read_kpts_mapping(p);
  ASSERT_EQ(t[5].size(), 2u);
  EXPECT_EQ(t[5][1].votes, 4);
  EXPECT_EQ(kpts_mapping_landmarks(t)[7], 7);
  v.keypoints[3].candidates.clear();
  EXPECT_THROW(write_kpts_mapping(p, v, 10), Error);
  write_npy(p, make_npy_int64({65, 10, 2}, std::vector<double>(1300, 1)));
  EXPECT_THROW(read_kpts_mapping(p), Error);
}

TEST(KptsMapping, ReadsGsnetStringTable) {
  SHAPEKIT_REQUIRE_SHARED();
  const auto t = read_kpts_mapping(test::gsnet_dir() / "kpts_mapping" / "kpts_mapping.npy");
  ASSERT_EQ(t.size(), 66u);
  EXPECT_EQ(t[0][0].vertex, 443);
  EXPECT_EQ(t[0][0].votes, 537);
  EXPECT_EQ(t[0].size(), 10u);
}

TEST(ImageSplit, FixedAndBalanced) {
  EXPECT_EQ(image_split_part(180116062619359LL), image_split_part(180116062619359LL));
  int b = 0;
  for (long long id = 0; id < 10000; ++id) b += image_split_part(id * 7919 + 171206000000000LL);
  EXPECT_NEAR(b, 5000, 300);
}

// The CLI end to end on a synthetic scene: bad cars are counted and skipped, unusable input is refused.
TEST(LandmarksCli, SkipsBadCarsAndRefusesUnusableInput) {
  test::TempDir dir;
  const CarMeshes m = sphere_meshes();
  write_obj(dir / "meshes" / "alpha.obj", m.by_model.at(0).V, m.by_model.at(0).F);
  std::ofstream(dir / "models.csv") << "id,name,category,category_id\n0,alpha,2x,0\n1,beta,2x,0\n";
  std::ofstream(dir / "camera.json")
      << R"({"fx": 800, "fy": 800, "cx": 320, "cy": 240, "image_width": 640, "image_height": 480})";
  nlohmann::json images = nlohmann::json::array(
      {{{"id", 1}, {"width", 640}, {"height", 480}}, {{"id", 2}, {"width", 1280}, {"height", 960}}});
  auto annotation = [&](long long id, int model, double tz, long long image) {
    CarAnnotation car = car_at(id, 0, 0);
    car.pose.t.z() = tz;
    nlohmann::json kp = nlohmann::json::array();
    const Eigen::MatrixXd P = project_posed(m.by_model.at(0).V, car_at(id, 0, 0).pose, camera());
    const auto front = vertices_with_visibility(m, car_at(id, 0, 0), true);
    for (int k = 0; k < 66; ++k) {
      const int v = front[k % front.size()];
      kp.push_back(P(v, 0));
      kp.push_back(P(v, 1));
      kp.push_back(2);
    }
    return nlohmann::json{{"id", id},
                          {"image_id", image},
                          {"category_id", model},
                          {"keypoints", kp},
                          {"bbox", {200, 100, 240, 240}},
                          {"pose", {0, 0, 0, 0, 0, tz}}};
  };
  auto run = [&](const std::vector<nlohmann::json>& cars) {
    std::ofstream(dir / "ann.json") << nlohmann::json{{"images", images}, {"annotations", cars}}.dump();
    return test::run_cli("landmarks --meshes '" + (dir / "meshes").string() + "' --annotations '" +
                         (dir / "ann.json").string() + "' --models '" + (dir / "models.csv").string() +
                         "' --intrinsics '" + (dir / "camera.json").string() + "' --out '" +
                         (dir / "out").string() +
                         "' --trust-all");  // the zero pose is upside down to the tilt test
  };
  auto r = run({annotation(0, 0, 6, 1), annotation(1, 0, -6, 1), annotation(2, 1, 6, 1),
                annotation(3, 7, 6, 1), annotation(4, 0, 6, 2)});
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("skipped 1 car(s): behind the camera"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skipped 1 car(s): missing mesh"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skipped 1 car(s): unknown model id"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("skipped 1 car(s): wrong image size"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 voting"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "kpts_mapping" / "kpts_mapping.npy"));
  const auto j = nlohmann::json::parse(std::ifstream(dir / "out" / "landmarks.json"));
  EXPECT_EQ(j["keypoints"].size(), 66u);
  EXPECT_EQ(j["cars"]["skipped"]["behind the camera"], 1);

  r = run({annotation(1, 0, -6, 1)});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("no usable annotated car"), std::string::npos) << r.output;
  r = run({annotation(2, 1, 6, 1)});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("none of the 1 annotated car models has a mesh"), std::string::npos) << r.output;
  Eigen::MatrixXd V2;
  Eigen::MatrixXi F2;
  uv_sphere(8, 10, 1.0, V2, F2);
  write_obj(dir / "meshes" / "1.obj", V2, F2);
  r = run({annotation(0, 0, 6, 1), annotation(2, 1, 6, 1)});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("shared vertex numbering"), std::string::npos) << r.output;
}

namespace {

// Five views of the sphere, keypoint 0 labelled at the projection of Σ w · V[F.row(f)] plus `noise` pixels
// (a fixed pattern per car).
std::vector<CarAnnotation> cars_seeing_point(const CarMeshes& m, int f, const Eigen::Vector3d& w,
                                             double noise) {
  const CarMesh& mesh = m.by_model.at(0);
  const Eigen::RowVector3d x =
      w(0) * mesh.V.row(mesh.F(f, 0)) + w(1) * mesh.V.row(mesh.F(f, 1)) + w(2) * mesh.V.row(mesh.F(f, 2));
  std::vector<CarAnnotation> cars;
  for (int c = 0; c < 5; ++c) {
    CarAnnotation car = car_at(c, 0.2 * (c - 2), 0.1 * c);
    const Eigen::MatrixXd p = project_posed(x, car.pose, camera());
    car.keypoints.row(0) << p(0, 0) + noise * std::cos(2.1 * c), p(0, 1) + noise * std::sin(1.3 * c + 0.4), 2;
    cars.push_back(car);
  }
  return cars;
}

// A face that faces the camera of car_at(0, 0, 0) squarely.
int front_face(const CarMeshes& m) {
  const CarMesh& mesh = m.by_model.at(0);
  int best = 0;
  for (int f = 0; f < mesh.F.rows(); ++f)
    if (mesh.V.row(mesh.F(f, 0)).z() < mesh.V.row(mesh.F(best, 0)).z()) best = f;
  return best;
}

std::vector<int> only_keypoint_0(int v) {
  std::vector<int> l(kNumCarKeypoints, -1);
  l[0] = v;
  return l;
}

}  // namespace

TEST(SurfacePoints, RecoversAGridPointAndIgnoresAnOutlier) {
  const CarMeshes m = sphere_meshes();
  const int f = front_face(m);
  const Eigen::Vector3d w(3.0 / 12, 5.0 / 12, 4.0 / 12);  // a point of the default grid, inside the face
  std::vector<CarAnnotation> cars = cars_seeing_point(m, f, w, 0);
  const int v = m.by_model.at(0).F(f, 2);
  SurfacePointFit fit = fit_surface_points(m, cars, camera(), only_keypoint_0(v));
  ASSERT_EQ(fit.points.size(), 66u);
  EXPECT_EQ(fit.points[0].face, f);
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(fit.points[0].vertices[c], m.by_model.at(0).F(f, c));
    EXPECT_NEAR(fit.points[0].weights[c], w(c), 1e-15);
  }
  EXPECT_NEAR(fit.cost_px[0], 0, 1e-9);
  EXPECT_GT(fit.vertex_cost_px[0], 1);
  EXPECT_EQ(fit.cars[0], 5);
  EXPECT_EQ(fit.points[5].face, -1);  // no landmark, no point
  EXPECT_TRUE(std::isnan(fit.cost_px[5]));
  // The refined landmark reprojects exactly; the vertex does not.
  const LandmarkError e =
      landmark_reprojection_error(surface_landmark_map(fit.points, m.vertex_count), m, cars, camera());
  EXPECT_NEAR(e.median_px, 0, 1e-9);
  EXPECT_GT(landmark_reprojection_error(only_keypoint_0(v), m, cars, camera()).median_px, 1);

  // A sixth car labels the keypoint 500 px off: it costs the cap and moves nothing.
  cars.push_back(cars[0]);
  cars.back().id = 99;
  cars.back().keypoints(0, 0) += 500;
  fit = fit_surface_points(m, cars, camera(), only_keypoint_0(v));
  EXPECT_EQ(fit.points[0].face, f);
  EXPECT_NEAR(fit.points[0].weights[1], w(1), 1e-15);
  EXPECT_NEAR(fit.cost_px[0], 20.0 / 6, 1e-9);
}

// The fit against the obvious search: every grid point of every face (rings large enough to reach all of
// them), each car projected on its own with project_posed, first minimum in (face, i, j) order.
TEST(SurfacePoints, MatchesBruteForceSearchForAnyThreadCount) {
  const CarMeshes m = sphere_meshes();
  const CarMesh& mesh = m.by_model.at(0);
  const int f = front_face(m);
  const std::vector<CarAnnotation> cars = cars_seeing_point(m, f, Eigen::Vector3d(0.21, 0.33, 0.46), 4);
  SurfacePointOptions o;
  o.rings = 100;
  o.subdivisions = 5;
  o.truncation_px = 6;
  const int v = mesh.F(f, 0);
  omp_set_num_threads(1);
  const SurfacePointFit one = fit_surface_points(m, cars, camera(), only_keypoint_0(v), o);
  omp_set_num_threads(2);
  const SurfacePointFit two = fit_surface_points(m, cars, camera(), only_keypoint_0(v), o);

  double best = 1e300;
  int best_face = -1;
  Eigen::Vector3d best_w;
  for (int g = 0; g < mesh.F.rows(); ++g)
    for (int i = 0; i <= 5; ++i)
      for (int j = 0; j <= 5 - i; ++j) {
        const Eigen::Vector3d w(i / 5.0, j / 5.0, (5 - i - j) / 5.0);
        double cost = 0;
        for (const CarAnnotation& car : cars) {
          const Eigen::RowVector3d x = w(0) * mesh.V.row(mesh.F(g, 0)) + w(1) * mesh.V.row(mesh.F(g, 1)) +
                                       w(2) * mesh.V.row(mesh.F(g, 2));
          const Eigen::MatrixXd p = project_posed(x, car.pose, camera());
          cost += std::min(std::hypot(p(0, 0) - car.keypoints(0, 0), p(0, 1) - car.keypoints(0, 1)), 6.0);
        }
        if (cost < best - 1e-9) best = cost, best_face = g, best_w = w;
      }
  for (const SurfacePointFit* fit : {&one, &two}) {
    EXPECT_EQ(fit->points[0].face, best_face);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(fit->points[0].weights[c], best_w(c), 1e-15);
    EXPECT_NEAR(fit->cost_px[0], best / cars.size(), 1e-9);
    EXPECT_LE(fit->cost_px[0], fit->vertex_cost_px[0]);
  }
  EXPECT_GT(best, 0);  // the noise keeps the search honest: no candidate is exact
}

TEST(SurfacePoints, RefusesBadInput) {
  const CarMeshes m = sphere_meshes();
  const std::vector<CarAnnotation> cars = cars_seeing_point(m, 0, Eigen::Vector3d(1, 0, 0), 0);
  SurfacePointOptions o;
  EXPECT_THROW(fit_surface_points(m, cars, camera(), std::vector<int>(3, 0)), Error);
  EXPECT_THROW(fit_surface_points(m, cars, camera(), only_keypoint_0(m.vertex_count)), Error);
  o.subdivisions = 0;
  EXPECT_THROW(fit_surface_points(m, cars, camera(), only_keypoint_0(0), o), Error);
  o = {};
  o.truncation_px = 0;
  EXPECT_THROW(fit_surface_points(m, cars, camera(), only_keypoint_0(0), o), Error);
  CarMeshes other = m;
  other.by_model[1] = m.by_model.at(0);
  other.by_model[1].F.row(0) = other.by_model[1].F.row(1);
  EXPECT_THROW(fit_surface_points(other, cars, camera(), only_keypoint_0(0)), Error);
}

TEST(LandmarkMap, RowsAreTheLandmarksWeights) {
  const CarMeshes m = sphere_meshes();
  const CarMesh& mesh = m.by_model.at(0);
  std::vector<int> ids(kNumCarKeypoints, -1);
  ids[0] = 7, ids[3] = 40;
  const LandmarkMap Lv = vertex_landmark_map(ids, m.vertex_count);
  const Eigen::MatrixXd LV = Lv * mesh.V;
  EXPECT_EQ(LV.row(0), mesh.V.row(7));
  EXPECT_EQ(LV.row(3), mesh.V.row(40));
  EXPECT_EQ(Lv.row(1).nonZeros(), 0);
  std::vector<SurfacePoint> points(kNumCarKeypoints);
  points[2] = {5, {mesh.F(5, 0), mesh.F(5, 1), mesh.F(5, 2)}, {0.25, 0.5, 0.25}};
  points[4] = vertex_surface_point(mesh.F, 40);
  const Eigen::MatrixXd LS = surface_landmark_map(points, m.vertex_count) * mesh.V;
  EXPECT_TRUE(LS.row(2).isApprox(0.25 * mesh.V.row(mesh.F(5, 0)) + 0.5 * mesh.V.row(mesh.F(5, 1)) +
                                 0.25 * mesh.V.row(mesh.F(5, 2))));
  EXPECT_EQ(LS.row(4), mesh.V.row(40));
  // The vertex form of the error is the map form of the same landmarks, bit for bit.
  const std::vector<CarAnnotation> cars = cars_seeing_point(m, front_face(m), Eigen::Vector3d(1, 0, 0), 2);
  const int v = mesh.F(front_face(m), 0);
  const LandmarkError a = landmark_reprojection_error(only_keypoint_0(v), m, cars, camera());
  const LandmarkError b =
      landmark_reprojection_error(vertex_landmark_map(only_keypoint_0(v), m.vertex_count), m, cars, camera());
  EXPECT_EQ(a.median_px, b.median_px);
  EXPECT_EQ(a.mean_px, b.mean_px);
  // Keypoint 0 is labelled: an empty row for it, or a map of the wrong width, is refused.
  EXPECT_THROW(
      landmark_reprojection_error(vertex_landmark_map(std::vector<int>(kNumCarKeypoints, -1), m.vertex_count),
                                  m, cars, camera()),
      Error);
  EXPECT_THROW(landmark_reprojection_error(vertex_landmark_map(ids, m.vertex_count + 1), m, cars, camera()),
               Error);
  points[2].weights = {0.5, 0.5, 0.5};
  EXPECT_THROW(surface_landmark_map(points, m.vertex_count), Error);
  points[2].weights = {1.5, -0.5, 0};
  EXPECT_THROW(surface_landmark_map(points, m.vertex_count), Error);
  points[2] = {};
  points[2].face = 0, points[2].vertices = {0, 1, m.vertex_count}, points[2].weights = {1, 0, 0};
  EXPECT_THROW(surface_landmark_map(points, m.vertex_count), Error);
  ids[0] = m.vertex_count;
  EXPECT_THROW(vertex_landmark_map(ids, m.vertex_count), Error);
  EXPECT_THROW(vertex_landmark_map(std::vector<int>(3, 0), m.vertex_count), Error);
}
