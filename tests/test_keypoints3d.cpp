// Landmarks from 3D keypoints (landmarks/keypoints3d.h): points placed on known vertices (± noise, in a
// foreign CAD frame) give back those vertices; ranking, ties and confidence by hand; every bad input a
// one-line error naming the file; the build refuses to combine landmark sources.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/landmarks/keypoints3d.h"
#include "libshape/pipeline/build_bundle.h"
#include "libshape/synth/synth_dataset.h"
#include "libshape/template/load_template.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;
using shape::test::TempDir;
constexpr int K = 66;

// Per car the template stretched per axis and jittered: one topology, different shapes.
std::vector<Eigen::MatrixXd> cars(int n, Eigen::MatrixXi& F, std::mt19937_64& rng) {
  Eigen::MatrixXd T;
  shape::load_template("", T, F);
  std::uniform_real_distribution<double> s(0.7, 1.3), j(-0.005, 0.005);
  std::vector<Eigen::MatrixXd> out;
  for (int c = 0; c < n; ++c) {
    Eigen::MatrixXd V = T * Eigen::Vector3d(0.9 * s(rng), 0.7 * s(rng), 2.2 * s(rng)).asDiagonal();
    for (Eigen::Index i = 0; i < V.size(); ++i) V.data()[i] += j(rng);
    out.push_back(V);
  }
  return out;
}

// A frame that is not the identity: CAD z up, x front, millimetres, offset.
shape::CanonicalFrame foreign_frame(double offset) {
  shape::CanonicalFrame f;
  f.rotation << 0, 1, 0,  //
      0, 0, 1,            //
      1, 0, 0;
  f.scale = 0.001;
  f.translation = Eigen::Vector3d(0.1, -0.2, offset);
  return f;
}

// CAD coordinates of bundle points under frame f (the inverse of apply_frame).
Eigen::MatrixXd to_cad(const shape::CanonicalFrame& f, const Eigen::MatrixXd& P) {
  return ((P.rowwise() - f.translation.transpose()) * f.rotation) / f.scale;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

nlohmann::json points_json(const Eigen::MatrixXd& P) {
  nlohmann::json a = nlohmann::json::array();
  for (int k = 0; k < P.rows(); ++k)
    a.push_back(P.row(k).allFinite() ? nlohmann::json{P(k, 0), P(k, 1), P(k, 2)} : nlohmann::json(nullptr));
  return a;
}

// The message of the shape::Error `f` throws ("" when it throws none).
template <class Fn>
std::string error_of(Fn&& f) {
  try {
    f();
  } catch (const shape::Error& e) {
    return e.what();
  }
  return "";
}

TEST(Keypoints3d, PointsOnKnownVerticesInACadFrameGiveThoseVertices) {
  std::mt19937_64 rng(7);
  Eigen::MatrixXi F;
  const std::vector<Eigen::MatrixXd> meshes = cars(5, F, rng);
  const int n = static_cast<int>(meshes[0].rows());
  std::vector<int> truth(n);
  for (int i = 0; i < n; ++i) truth[i] = i;
  std::shuffle(truth.begin(), truth.end(), rng);
  truth.resize(K);

  // Each car's points on its true vertices, ± 1 mm, written in the car's own CAD frame (mm, rotated).
  TempDir dir("kp3d");
  nlohmann::json models = nlohmann::json::object();
  std::vector<std::string> names;
  std::vector<shape::CanonicalFrame> frames;
  std::normal_distribution<double> noise(0, 0.001);
  for (size_t c = 0; c < meshes.size(); ++c) {
    Eigen::MatrixXd P(K, 3);
    for (int k = 0; k < K; ++k)
      P.row(k) = meshes[c].row(truth[k]) + Eigen::RowVector3d(noise(rng), noise(rng), noise(rng));
    if (c == 1) P.row(3).setConstant(NAN);  // unknown on one car
    names.push_back("car" + std::to_string(c));
    frames.push_back(foreign_frame(0.3 * c));
    models[names.back()] = points_json(to_cad(frames.back(), P));
  }
  write(dir / "k.json", nlohmann::json{{"frame", "cad"}, {"models", models}}.dump());
  const shape::Keypoints3dFile file = shape::read_keypoints3d(dir / "k.json");
  EXPECT_TRUE(file.names.empty());
  const auto points = shape::keypoints3d_in_bundle_frame(file, dir / "k.json", names, frames);
  const shape::Keypoints3dSelection sel = shape::select_keypoints3d(meshes, points, F, 10, "k.json");

  ASSERT_EQ(sel.table.size(), static_cast<size_t>(K));
  for (int k = 0; k < K; ++k) {
    const long long with = k == 3 ? 4 : 5;
    ASSERT_EQ(sel.table[k].size(), 1u) << k;  // every car agrees: one candidate
    EXPECT_EQ(sel.table[k][0].vertex, truth[k]) << k;
    EXPECT_EQ(sel.table[k][0].votes, with) << k;
    const shape::Keypoint3dFigures& f = sel.keypoints[k];
    EXPECT_EQ(f.vertex, truth[k]);
    EXPECT_EQ(f.models_with_point, with);
    EXPECT_EQ(f.margin, with);
    EXPECT_FALSE(f.runner_up);
    EXPECT_LT(f.mean_distance_mm, 4.0);
    EXPECT_NEAR(f.mean_distance_mm, f.mean_nearest_mm, 1e-9);
    EXPECT_NEAR(f.confidence, std::exp(-f.mean_distance_mm / sel.spacing_mm), 1e-12);
    EXPECT_GT(f.confidence, 0.9);
  }
  EXPECT_TRUE(sel.shared_vertices.empty());

  // Without the frame (the CAD coordinates taken as bundle coordinates) the points miss: the frame matters.
  std::vector<shape::CanonicalFrame> identity(frames.size());
  const auto raw = shape::keypoints3d_in_bundle_frame(file, dir / "k.json", names, identity);
  const shape::Keypoints3dSelection wrong = shape::select_keypoints3d(meshes, raw, F, 10, "k.json");
  int right = 0;
  for (int k = 0; k < K; ++k) right += wrong.table[k][0].vertex == truth[k];
  EXPECT_LT(right, 5);
}

TEST(Keypoints3d, RanksByVotesThenMeanDistanceAndConfidenceUsesTheLandmark) {
  // Three cars, all the template: keypoint 0 on vertex a on two cars, b on one; keypoint 1 on a once and
  // on b once (a tie) with b nearer; every other keypoint exactly on vertex k.
  Eigen::MatrixXd T;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const std::vector<Eigen::MatrixXd> meshes(3, T);
  std::vector<Eigen::MatrixXd> points(3, Eigen::MatrixXd(K, 3));
  for (int c = 0; c < 3; ++c)
    for (int k = 0; k < K; ++k) points[c].row(k) = T.row(k + 100);
  const int a = 10, b = 20;
  const Eigen::RowVector3d up(0, 0, 1);
  points[0].row(0) = T.row(a) + 0.002 * up;
  points[1].row(0) = T.row(a);
  points[2].row(0) = T.row(b);
  points[0].row(1) = T.row(a) + 0.004 * up;
  points[1].row(1) = T.row(b) + 0.001 * up;
  points[2].row(1).setConstant(NAN);
  const shape::Keypoints3dSelection sel = shape::select_keypoints3d(meshes, points, F, 1, "k.json");
  ASSERT_EQ(sel.table[0].size(), 1u);  // top = 1 keeps the landmark only
  EXPECT_EQ(sel.table[0][0].vertex, a);
  EXPECT_EQ(sel.table[0][0].votes, 2);
  EXPECT_EQ(sel.keypoints[0].margin, 1);
  ASSERT_TRUE(sel.keypoints[0].runner_up);
  EXPECT_EQ(sel.keypoints[0].runner_up->vertex, b);
  EXPECT_EQ(sel.table[1][0].vertex, b);  // 1 : 1, b nearer
  EXPECT_EQ(sel.keypoints[1].margin, 0);

  // The spacing by hand: mean length of the template's undirected edges.
  std::set<std::pair<int, int>> edges;
  for (int f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) edges.insert(std::minmax(F(f, c), F(f, (c + 1) % 3)));
  double s = 0;
  for (const auto& [i, j] : edges) s += (T.row(i) - T.row(j)).norm();
  s /= static_cast<double>(edges.size());
  EXPECT_NEAR(sel.spacing_mm, 1000 * s, 1e-9);
  // Keypoint 0: distances to the landmark a are 2 mm, 0 and |T_b − T_a|; all three count.
  const double d0 = (0.002 + 0 + (T.row(b) - T.row(a)).norm()) / 3;
  EXPECT_NEAR(sel.keypoints[0].mean_distance_mm, 1000 * d0, 1e-9);
  EXPECT_NEAR(sel.keypoints[0].confidence, std::exp(-d0 / s), 1e-12);
  EXPECT_NEAR(sel.keypoints[0].mean_nearest_mm, 1000 * 0.002 / 3, 1e-9);
  EXPECT_NEAR(sel.keypoints[5].confidence, 1.0, 1e-12);
}

TEST(Keypoints3d, KeypointsSharingAVertexAreListed) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  Eigen::MatrixXd P(K, 3);
  for (int k = 0; k < K; ++k) P.row(k) = T.row(k);
  P.row(7) = T.row(3);
  const auto sel = shape::select_keypoints3d({T}, {P}, F, 10, "k.json");
  ASSERT_EQ(sel.shared_vertices.size(), 1u);
  EXPECT_EQ(sel.shared_vertices[0], (std::vector<int>{3, 7}));
  EXPECT_EQ(sel.keypoints[7].shares_vertex_with, std::vector<int>{3});
}

TEST(Keypoints3d, BadInputIsOneLineNamingTheFile) {
  TempDir dir("kp3d");
  const fs::path p = dir / "points.json";
  const std::string good_point = "[0.1, 0.2, 0.3]";
  auto list = [&](int count, const std::string& at5) {
    std::string s = "[";
    for (int k = 0; k < count; ++k) s += (k ? "," : "") + (k == 5 ? at5 : good_point);
    return s + "]";
  };
  auto doc = [&](const std::string& models, const std::string& extra = "") {
    return "{\"frame\": \"cad\"" + extra + ", \"models\": " + models + "}";
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{not json", "not JSON"},
      {"[1, 2]", "not a 3D keypoints file"},
      {"{\"models\": {\"a\": " + list(66, good_point) + "}}", "\"frame\" must be \"cad\""},
      {"{\"frame\": \"bundle\", \"models\": {\"a\": " + list(66, good_point) + "}}",
       "\"frame\" must be \"cad\""},
      {"{\"frame\": \"cad\"}", "\"models\" must be"},
      {doc("{}"), "\"models\" must be"},
      {doc("{\"a\": " + list(65, good_point) + "}"), "model 'a': 65 points, expected 66"},
      {doc("{\"a\": 3}"), "model 'a': expected a list of 66 points"},
      {doc("{\"a\": " + list(66, "[0.1, NaN, 0.3]") + "}"), "not JSON"},
      {doc("{\"a\": " + list(66, "[0.1, 1e999, 0.3]") + "}"), "not JSON"},
      {doc("{\"a\": " + list(66, "[0.1, \"0.2\", 0.3]") + "}"), "keypoint 5: expected [x, y, z]"},
      {doc("{\"a\": " + list(66, "[0.1, 0.2]") + "}"), "keypoint 5: expected [x, y, z]"},
      {doc("{\"a\": " + list(66, good_point) + "}", ", \"names\": [\"x\"]"), "\"names\" must list 66"},
  };
  for (const auto& [text, expect] : cases) {
    write(p, text);
    const std::string e = error_of([&] { shape::read_keypoints3d(p); });
    EXPECT_NE(e.find("'" + p.string() + "'"), std::string::npos) << text << " → " << e;
    EXPECT_NE(e.find(expect), std::string::npos) << text << " → " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  EXPECT_NE(error_of([&] { shape::read_keypoints3d(dir / "none.json"); }).find("cannot be read"),
            std::string::npos);

  write(p, doc("{\"a\": " + list(66, "null") + ", \"b\": " + list(66, good_point) + "}"));
  const shape::Keypoints3dFile f = shape::read_keypoints3d(p);
  EXPECT_TRUE(std::isnan(f.models.at("a")(5, 1)));
  std::string e = error_of([&] { shape::check_keypoints3d_models(f, p, {"a", "b", "c"}); });
  EXPECT_NE(e.find("'" + p.string() + "': no points for model 'c'"), std::string::npos) << e;
  e = error_of([&] { shape::check_keypoints3d_models(f, p, {"a"}); });
  EXPECT_NE(e.find("'" + p.string() + "': model 'b' is not a model of the CAD set"), std::string::npos) << e;
  EXPECT_EQ(error_of([&] { shape::check_keypoints3d_models(f, p, {"b", "a"}); }), "");

  // A keypoint known on no model leaves no landmark: refused, naming the file.
  Eigen::MatrixXd T;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  Eigen::MatrixXd P = T.topRows(K);
  P.row(9).setConstant(NAN);
  e = error_of([&] { shape::select_keypoints3d({T}, {P}, F, 10, p.string()); });
  EXPECT_NE(e.find("'" + p.string() + "': keypoint 9 has a point on no converted model"), std::string::npos)
      << e;
}

TEST(Keypoints3d, BuildTakesOneLandmarkSourceAndChecksTheFileFirst) {
  TempDir dir("kp3d");
  shape::SynthOptions so;
  so.cars = 2;
  so.instances_per_car = 1;
  shape::write_synth_dataset(dir / "in", so);
  shape::BuildOptions o;
  o.cad_dir = dir / "in" / "car_models_json";
  o.models = dir / "in" / "car_models.csv";
  o.out = dir / "out";
  o.keypoints3d = dir / "in" / "keypoints3d.json";
  EXPECT_EQ(error_of([&] { shape::validate_build_options(o); }), "");

  shape::BuildOptions both = o;
  both.annotations = dir / "in" / "keypoints_vote.json";
  EXPECT_NE(error_of([&] {
              shape::validate_build_options(both);
            }).find("--keypoints3d and --annotations/--intrinsics cannot be combined"),
            std::string::npos);
  both = o;
  both.landmarks_from = dir / "other";
  EXPECT_NE(error_of([&] {
              shape::validate_build_options(both);
            }).find("--keypoints3d and --landmarks-from cannot be combined"),
            std::string::npos);

  // The file is read and matched to car_models.csv before any conversion.
  nlohmann::json j = nlohmann::json::parse(std::ifstream(o.keypoints3d));
  j["models"]["no-such-car"] = j["models"].begin().value();
  write(dir / "extra.json", j.dump());
  o.keypoints3d = dir / "extra.json";
  EXPECT_NE(error_of([&] { shape::validate_build_options(o); }).find("model 'no-such-car' is not a model"),
            std::string::npos);
  j["models"].erase("no-such-car");
  j["models"].erase(j["models"].begin());
  write(dir / "missing.json", j.dump());
  o.keypoints3d = dir / "missing.json";
  EXPECT_NE(error_of([&] { shape::validate_build_options(o); }).find("no points for model"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(o.out / "converted"));
}

}  // namespace
