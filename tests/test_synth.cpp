// shapekit synth: the procedural default input (libshape/synth).
#include <fstream>
#include <iterator>
#include <set>

#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/eval/point_mesh_distance.h"
#include "libshape/io/annotations.h"
#include "libshape/io/car_models.h"
#include "libshape/io/read_mesh.h"
#include "libshape/mesh/mesh_info.h"
#include "libshape/render/pose_projection.h"
#include "libshape/synth/procedural_car.h"
#include "libshape/synth/synth_dataset.h"
#include "test_support.h"

namespace fs = std::filesystem;
using shape::test::TempDir;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST(Synth, CarsAreCadLikeSoupsInApolloFrame) {
  std::mt19937_64 rng(7);
  std::set<long> vertex_counts;
  for (auto body :
       {shape::CarBody::Sedan, shape::CarBody::Hatchback, shape::CarBody::SUV, shape::CarBody::Pickup}) {
    const shape::ProceduralCar car = shape::make_procedural_car(body, "c", rng);
    const shape::MeshInfo info = shape::mesh_info(car.V, car.F);
    vertex_counts.insert(info.vertices);
    // Body panels, 4 tyres, 4 hubs, 2 mirrors, seats, dashboard, column: a soup, not one closed surface.
    EXPECT_GE(info.components, 15);
    EXPECT_FALSE(info.oriented);  // some wheels are wound the other way
    EXPECT_EQ(info.referenced_vertices, info.vertices);
    EXPECT_EQ(info.degenerate_faces, 0);
    // Centred box; x width, y height, z length in metres.
    EXPECT_NEAR((info.bbox_min + info.bbox_max).norm(), 0, 1e-9);
    const Eigen::Vector3d size = info.bbox_max - info.bbox_min;
    EXPECT_GT(size.z(), 3.4);
    EXPECT_LT(size.z(), 5.7);
    EXPECT_GT(size.x(), 1.5);
    EXPECT_LT(size.x(), 2.2);
    EXPECT_GT(size.y(), 1.2);
    EXPECT_LT(size.y(), 2.0);
    // y points down: the roof keypoints are above (smaller y than) the wheel hubs.
    EXPECT_LT(car.keypoints(13, 1), car.keypoints(0, 1) - 0.5);
    // Front (+z) wheel ahead of the rear one; the left side mirrors the right.
    EXPECT_GT(car.keypoints(0, 2), car.keypoints(2, 2));
    for (int k = 0; k < 33; ++k) {
      EXPECT_NEAR(car.keypoints(k, 0), -car.keypoints(k + 33, 0), 1e-12);
      EXPECT_GT(car.keypoints(k, 0), 0) << shape::keypoint_names()[k];
    }
    // Right-side keypoints lie on the mesh; the left ones, mirrored, within the difference of the quads'
    // diagonals (the triangulation is not mirror-symmetric).
    const Eigen::VectorXd d = shape::point_mesh_distances(car.keypoints, car.V, car.F);
    EXPECT_LT(d.head(33).maxCoeff(), 1e-6);
    EXPECT_LT(d.maxCoeff(), 0.01);
  }
  EXPECT_EQ(vertex_counts.size(), 4u);  // differing topology
  EXPECT_EQ(shape::keypoint_names().size(), 66u);
}

TEST(Synth, DatasetReadsAsApolloCar3DAndKeypointsReproject) {
  TempDir dir("synth");
  shape::SynthOptions o;
  o.cars = 4;
  o.instances_per_car = 5;
  o.keypoint_noise_px = 0;
  o.seed = 11;
  const shape::SynthSummary s = shape::write_synth_dataset(dir.path(), o);
  EXPECT_EQ(s.cars, 4);
  EXPECT_EQ(s.annotations, 20);

  const auto models = shape::read_car_models(dir / "car_models.csv");
  ASSERT_EQ(models.size(), 4u);
  EXPECT_EQ(models[1].category, "2x");
  EXPECT_EQ(models[2].category, "SUV");
  EXPECT_EQ(models[3].name, "synth-pickup-03");
  const shape::Intrinsics K = shape::read_camera_intrinsics(dir / "camera_intrinsic.json");
  const shape::KeypointAnnotations ann =
      shape::read_keypoint_annotations(dir / "keypoints_vote.json", models, K);
  EXPECT_EQ(ann.issues.total(), 0);
  ASSERT_EQ(ann.cars.size(), 20u);

  // The same generator sequence rebuilds the cars: labelled keypoints are their projections (no noise).
  std::mt19937_64 rng(o.seed);
  std::vector<shape::ProceduralCar> cars;
  for (const auto& m : models) {
    cars.push_back(shape::make_procedural_car(shape::synth_body(m.id), m.name, rng));
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    shape::read_mesh(dir / "car_models_json" / (m.name + ".json"), V, F);
    EXPECT_EQ(V.rows(), cars.back().V.rows());
    EXPECT_LT((V - cars.back().V).cwiseAbs().maxCoeff(), 1e-6);
    EXPECT_EQ(F, cars.back().F);
  }
  long labelled = 0;
  for (const auto& a : ann.cars) {
    const Eigen::MatrixXd P = shape::project_posed(cars[a.model_id].keypoints, a.pose, K);
    for (int k = 0; k < 66; ++k) {
      if (!a.labelled(k)) continue;
      ++labelled;
      EXPECT_NEAR(a.keypoints(k, 0), P(k, 0), 0.006);
      EXPECT_NEAR(a.keypoints(k, 1), P(k, 1), 0.006);
      EXPECT_GE(P(k, 0), 0);
      EXPECT_LT(P(k, 0), K.width);
    }
    // Upright: the roof projects above the wheel hubs.
    EXPECT_LT(shape::project_posed(cars[a.model_id].keypoints.row(13), a.pose, K)(0, 1),
              shape::project_posed(cars[a.model_id].keypoints.row(0), a.pose, K)(0, 1));
  }
  // The depth test hides the far side: about half the keypoints are labelled, never all or none.
  EXPECT_GT(labelled, 20 * 66 / 4);
  EXPECT_LT(labelled, 20 * 66 * 3 / 4);
}

TEST(Synth, DeterministicForASeed) {
  TempDir a("synth"), b("synth"), c("synth");
  shape::SynthOptions o;
  o.cars = 3;
  o.instances_per_car = 2;
  shape::write_synth_dataset(a.path(), o);
  shape::write_synth_dataset(b.path(), o);
  o.seed = 2;
  shape::write_synth_dataset(c.path(), o);
  for (const char* f : {"car_models.csv", "camera_intrinsic.json", "keypoints_vote.json", "keypoints3d.json",
                        "car_models_json/synth-suv-02.json"})
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f;
  EXPECT_NE(slurp(a / "keypoints_vote.json"), slurp(c / "keypoints_vote.json"));
  EXPECT_NE(slurp(a / "car_models_json/synth-suv-02.json"), slurp(c / "car_models_json/synth-suv-02.json"));
}

TEST(Synth, RejectsBadOptions) {
  TempDir dir("synth");
  shape::SynthOptions o;
  o.cars = 0;
  EXPECT_THROW(shape::write_synth_dataset(dir.path(), o), shape::Error);
  o = {};
  o.keypoint_noise_px = -1;
  EXPECT_THROW(shape::write_synth_dataset(dir.path(), o), shape::Error);
  o = {};
  o.instances_per_car = 0;
  EXPECT_THROW(shape::write_synth_dataset(dir.path(), o), shape::Error);
}

TEST(Synth, Cli) {
  TempDir dir("synth");
  const auto r = shape::test::run_cli("synth --out '" + (dir / "set").string() + "' --cars 3 --instances 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("wrote 3 cars"), std::string::npos) << r.output;
  for (const char* f : {"car_models.csv", "camera_intrinsic.json", "keypoints_vote.json", "keypoints3d.json"})
    EXPECT_TRUE(fs::is_regular_file(dir / "set" / f)) << f;
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "set" / "car_models_json"), fs::directory_iterator()),
            3);
  const auto bad = shape::test::run_cli("synth --out '" + (dir / "x").string() + "' --cars 0");
  EXPECT_NE(bad.status, 0);
  EXPECT_NE(bad.output.find("--cars: value 0 not in [1, 100000]"), std::string::npos) << bad.output;
}
