#include "libshape/synth/synth_dataset.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/core/portable_random.h"
#include "libshape/io/annotations.h"
#include "libshape/io/atomic_write.h"
#include "libshape/landmarks/visible_vertices.h"
#include "libshape/render/pose_projection.h"
#include "libshape/synth/procedural_car.h"

namespace shape {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A 3384 × 2710 camera like ApolloCar3D's (round numbers of our own).
Intrinsics synth_intrinsics() {
  Intrinsics K;
  K.fx = 2300, K.fy = 2300, K.cx = 1692, K.cy = 1355, K.width = 3384, K.height = 2710;
  return K;
}

double round_to(double v, double step) { return std::round(v / step) * step; }

nlohmann::json car_json(const ProceduralCar& car) {
  nlohmann::json verts = nlohmann::json::array(), faces = nlohmann::json::array();
  for (int i = 0; i < car.V.rows(); ++i)
    verts.push_back({round_to(car.V(i, 0), 1e-6), round_to(car.V(i, 1), 1e-6), round_to(car.V(i, 2), 1e-6)});
  for (int i = 0; i < car.F.rows(); ++i) faces.push_back({car.F(i, 0) + 1, car.F(i, 1) + 1, car.F(i, 2) + 1});
  return {{"car_type", car_body_category(car.body)}, {"vertices", verts}, {"faces", faces}};
}

// A pose that puts the car upright on the road in front of the camera, inside the image.
CarPose draw_pose(const ProceduralCar& car, const Intrinsics& K, std::mt19937_64& rng) {
  // The heading turns the car about the camera's vertical axis, which is `pitch` in this convention; the
  // model's y points down, so roll ≈ π stands it upright. Headings beyond ±π/2 are written as ApolloCar3D
  // writes them, (roll, pitch, yaw) ≈ (0, π − heading, π), the same rotation with pitch in [−π/2, π/2].
  CarPose pose;
  const double heading = portable_uniform(rng, -kPi, kPi);
  const double tilt_x = portable_uniform(rng, -0.03, 0.03), tilt_z = portable_uniform(rng, -0.03, 0.03);
  if (std::abs(heading) <= kPi / 2) {
    pose.roll = kPi + tilt_x, pose.pitch = heading, pose.yaw = tilt_z;
  } else {
    pose.roll = tilt_x, pose.pitch = (heading > 0 ? kPi : -kPi) - heading, pose.yaw = kPi + tilt_z;
  }
  const double tz = portable_uniform(rng, 7, 22);
  const double height = car.V.col(1).maxCoeff() - car.V.col(1).minCoeff();
  const double camera_height = 1.6;  // metres above the road; camera y points down
  pose.t = {portable_uniform(rng, -0.45, 0.45) * tz * K.width / (2 * K.fx), camera_height - height / 2, tz};
  return pose;
}

}  // namespace

CarBody synth_body(int index) {
  static const CarBody cycle[4] = {CarBody::Sedan, CarBody::Hatchback, CarBody::SUV, CarBody::Pickup};
  return cycle[((index % 4) + 4) % 4];
}

SynthSummary write_synth_dataset(const std::filesystem::path& dir, const SynthOptions& o) {
  if (o.cars < 1 || o.instances_per_car < 1 || o.cars_per_image < 1)
    throw Error("synth: cars, instances per car and cars per image must be at least 1");
  if (!std::isfinite(o.keypoint_noise_px) || o.keypoint_noise_px < 0)
    throw Error("synth: keypoint noise must be a finite number >= 0");

  std::mt19937_64 rng(o.seed);
  std::vector<ProceduralCar> cars;
  SynthSummary summary;
  std::ostringstream csv;
  csv << "id,name,category,category_id\n";
  for (int i = 0; i < o.cars; ++i) {
    char name[64];
    const CarBody body = synth_body(i);
    const char* word = body == CarBody::Sedan       ? "sedan"
                       : body == CarBody::Hatchback ? "hatchback"
                       : body == CarBody::SUV       ? "suv"
                                                    : "pickup";
    std::snprintf(name, sizeof name, "synth-%s-%02d", word, i);
    cars.push_back(make_procedural_car(body, name, rng));
    const ProceduralCar& car = cars.back();
    write_text_atomically(dir / "car_models_json" / (car.name + ".json"), car_json(car).dump());
    const std::string category = car_body_category(car.body);
    csv << i << "," << car.name << "," << category << ","
        << (category == "2x"   ? 0
            : category == "3x" ? 1
                               : 2)
        << "\n";
    summary.vertices += car.V.rows();
    summary.faces += car.F.rows();
  }
  write_text_atomically(dir / "car_models.csv", csv.str());

  const Intrinsics K = synth_intrinsics();
  const nlohmann::json intrinsics = {{"image_width", K.width},
                                     {"image_height", K.height},
                                     {"fx", K.fx},
                                     {"fy", K.fy},
                                     {"cx", K.cx},
                                     {"cy", K.cy}};
  write_text_atomically(dir / "camera_intrinsic.json", intrinsics.dump(2) + "\n");

  nlohmann::json images = nlohmann::json::array(), annotations = nlohmann::json::array(),
                 categories = nlohmann::json::array();
  const int total = o.cars * o.instances_per_car;
  const int n_images = (total + o.cars_per_image - 1) / o.cars_per_image;
  for (int m = 0; m < n_images; ++m) {
    char file[64];
    std::snprintf(file, sizeof file, "synth_%04d.jpg", m);
    images.push_back({{"id", 1000 + m}, {"file_name", file}, {"width", K.width}, {"height", K.height}});
  }
  for (int a = 0; a < total; ++a) {
    const int c = a % o.cars;
    const ProceduralCar& car = cars[c];
    const CarPose pose = draw_pose(car, K, rng);
    // The keypoints ride along as extra points without faces, so one depth test covers them.
    Eigen::MatrixXd pts(car.V.rows() + car.keypoints.rows(), 3);
    pts << car.V, car.keypoints;
    const Eigen::MatrixXd P = project_posed(pts, pose, K);
    const std::vector<bool> visible = visible_vertices(P, car.F, K.width, K.height, 0.02);

    const Eigen::MatrixXd Pm = P.topRows(car.V.rows());
    const double u0 = std::max(0.0, Pm.col(0).minCoeff()), v0 = std::max(0.0, Pm.col(1).minCoeff());
    const double u1 = std::min<double>(K.width, Pm.col(0).maxCoeff()),
                 v1 = std::min<double>(K.height, Pm.col(1).maxCoeff());
    nlohmann::json kp = nlohmann::json::array();
    int labelled = 0;
    for (int k = 0; k < kNumCarKeypoints; ++k) {
      const int row = static_cast<int>(car.V.rows()) + k;
      const double du = o.keypoint_noise_px * portable_normal(rng),
                   dv = o.keypoint_noise_px * portable_normal(rng);
      if (visible[row]) {
        kp.push_back(round_to(P(row, 0) + du, 0.01));
        kp.push_back(round_to(P(row, 1) + dv, 0.01));
        kp.push_back(2);
        ++labelled;
      } else {
        kp.insert(kp.end(), {0, 0, 0});
      }
    }
    summary.labelled_keypoints += labelled;
    annotations.push_back({{"id", a},
                           {"image_id", 1000 + a / o.cars_per_image},
                           {"category_id", c},
                           {"keypoints", kp},
                           {"num_keypoints", labelled},
                           {"bbox", {u0, v0, u1 - u0, v1 - v0}},
                           {"area", (u1 - u0) * (v1 - v0)},
                           {"iscrowd", 0},
                           {"segmentation", nlohmann::json::array()},
                           {"pose", {pose.roll, pose.pitch, pose.yaw, pose.t.x(), pose.t.y(), pose.t.z()}}});
  }
  for (int c = 0; c < o.cars; ++c)
    categories.push_back(
        {{"supercategory", "car"}, {"id", c}, {"name", cars[c].name}, {"keypoints", keypoint_names()}});
  const nlohmann::json doc = {
      {"info",
       {{"description", "shapekit synth: procedural cars, 66 keypoints projected from known poses"},
        {"seed", o.seed}}},
      {"images", images},
      {"annotations", annotations},
      {"categories", categories}};
  write_text_atomically(dir / "keypoints_vote.json", doc.dump() + "\n");

  // The same keypoints in 3D, each car's in its CAD file's own frame (`shapekit build --keypoints3d`).
  nlohmann::json models = nlohmann::json::object();
  for (const ProceduralCar& car : cars) {
    nlohmann::json pts = nlohmann::json::array();
    for (int k = 0; k < car.keypoints.rows(); ++k)
      pts.push_back({round_to(car.keypoints(k, 0), 1e-6), round_to(car.keypoints(k, 1), 1e-6),
                     round_to(car.keypoints(k, 2), 1e-6)});
    models[car.name] = pts;
  }
  write_text_atomically(
      dir / "keypoints3d.json",
      nlohmann::json{{"frame", "cad"}, {"names", keypoint_names()}, {"models", models}}.dump() + "\n");

  summary.cars = o.cars;
  summary.images = n_images;
  summary.annotations = total;
  return summary;
}

}  // namespace shape
