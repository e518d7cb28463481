// The CAD's sagittal plane (mesh/sagittal_plane.h): found on a symmetric car moved along its width, not
// moved by a one-sided part that moves the bounding box's centre, used as the mirror plane of symmetric
// conversion (exactly, end to end through `shapekit deform`), and its errors.
#include <cmath>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <omp.h>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/deform/deform_options_json.h"
#include "libshape/io/read_mesh.h"
#include "libshape/io/write_mesh.h"
#include "libshape/mesh/canonical_frame.h"
#include "libshape/mesh/sagittal_plane.h"
#include "libshape/synth/procedural_car.h"
#include "libshape/template/load_template.h"
#include "libshape/template/mirror_map.h"
#include "test_support.h"

namespace {

constexpr double kDx = 0.137;  // the car's mirror plane, metres off x = 0

// A procedural sedan (mirror-symmetric body, wheels and mirrors; its steering column is on one side)
// moved by kDx along its width.
shape::ProceduralCar moved_car() {
  std::mt19937_64 rng(5);
  shape::ProceduralCar car = shape::make_procedural_car(shape::CarBody::Sedan, "car", rng);
  car.V.col(0).array() += kDx;
  return car;
}

// The car with a box on its right flank only (a side step or a ladder), standing `out` metres beyond the
// body's width: the bounding box's centre moves by out / 2, the mirror plane does not.
void add_side_box(shape::ProceduralCar& car, double out) {
  const double right = car.V.col(0).maxCoeff();
  const Eigen::Vector3d lo(right - 0.05, car.V.col(1).maxCoeff() - 0.7, -1.2),
      hi(right + out, car.V.col(1).maxCoeff() - 0.2, 1.2);
  const Eigen::Index v0 = car.V.rows(), f0 = car.F.rows();
  car.V.conservativeResize(v0 + 8, 3);
  for (int i = 0; i < 8; ++i)
    car.V.row(v0 + i) << (i & 1 ? hi : lo).x(), (i & 2 ? hi : lo).y(), (i & 4 ? hi : lo).z();
  Eigen::MatrixXi B(12, 3);
  B << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3,
      7, 5;
  car.F.conservativeResize(f0 + 12, 3);
  car.F.bottomRows(12) = B.array() + static_cast<int>(v0);
}

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

}  // namespace

// (a) A symmetric car moved along its width: the plane is found at the move, within 1 mm (the refinement
// stops at 1e-4 of the width, 0.2 mm), and the car has no notable asymmetry.
TEST(SagittalPlane, FindsTheMirrorPlaneOfAMovedSymmetricCar) {
  const shape::ProceduralCar car = moved_car();
  const shape::SagittalPlane p = shape::sagittal_plane(car.V, car.F, {}, "car.obj");
  EXPECT_NEAR(p.offset, kDx, 1e-3);
  EXPECT_NEAR(p.box_center, kDx, 1e-9);  // symmetric body: the box agrees
  EXPECT_FALSE(p.at_search_limit);
  EXPECT_LT(p.asymmetry, 1e-4);
  EXPECT_LT(p.far_share, 0.01);
  EXPECT_TRUE(shape::asymmetry_warning(p).empty());
  // The plane scores better than planes 1 cm to either side (the statistic has its minimum there).
  for (double d : {-0.01, 0.01})
    EXPECT_GT(shape::sagittal_plane_at(car.V, car.F, p.offset + d, {}, "car.obj").asymmetry,
              10 * p.asymmetry);
  // Deterministic, and independent of the thread count.
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const shape::SagittalPlane q = shape::sagittal_plane(car.V, car.F, {}, "car.obj");
  omp_set_num_threads(threads);
  EXPECT_EQ(nlohmann::json(q), nlohmann::json(p));
}

// (b) The same car with a one-sided part moving the box's centre by 10 cm: the plane stays at the car's
// own (within 2 mm), the box centre is off by the part, and the asymmetry figures rise and are reported.
TEST(SagittalPlane, AOneSidedPartMovesTheBoxCentreButNotThePlane) {
  shape::ProceduralCar car = moved_car();
  const shape::SagittalPlane clean = shape::sagittal_plane(car.V, car.F, {}, "car.obj");
  add_side_box(car, 0.2);
  const shape::SagittalPlane p = shape::sagittal_plane(car.V, car.F, {}, "car+box.obj");
  EXPECT_NEAR(p.offset, kDx, 2e-3);
  EXPECT_NEAR(p.box_center - kDx, 0.1, 1e-9);
  EXPECT_GT(std::abs(p.box_center - p.offset), 0.095);
  EXPECT_LT(clean.far_share, shape::kNotableFarShare);
  EXPECT_GT(p.far_share, shape::kNotableFarShare);
  EXPECT_GT(p.asymmetry, clean.asymmetry);
  EXPECT_GT(p.box_asymmetry, 5 * p.asymmetry);  // the box's plane is far worse
  EXPECT_NE(shape::asymmetry_warning(p).find("asymmetric CAD"), std::string::npos);
  // The fixed-plane measure at the box centre agrees with the search's own figure there.
  const shape::SagittalPlane b = shape::sagittal_plane_at(car.V, car.F, p.box_center, {}, "car+box.obj");
  EXPECT_DOUBLE_EQ(b.offset, p.box_center);
  EXPECT_DOUBLE_EQ(b.asymmetry, p.box_asymmetry);
}

// --center puts the sagittal plane, not the box's centre, at x = 0 (height and length on the box).
TEST(SagittalPlane, CenterCentresTheWidthOnThePlane) {
  shape::ProceduralCar car = moved_car();
  add_side_box(car, 0.2);
  shape::FrameOptions o;
  o.center = true;
  const shape::CanonicalFrame f = shape::canonical_frame(car.V, car.F, o, "car+box.obj");
  ASSERT_TRUE(f.identity_rotation());
  Eigen::MatrixXd C;
  shape::apply_frame(f, car.V, C);
  EXPECT_NEAR(f.translation.x(), -kDx, 2e-3);
  const Eigen::RowVector3d lo = C.colwise().minCoeff(), hi = C.colwise().maxCoeff();
  EXPECT_NEAR(0.5 * (lo.x() + hi.x()), 0.1, 2e-3);  // the box's centre is the part's doing
  EXPECT_NEAR(lo.y() + hi.y(), 0, 1e-9);
  EXPECT_NEAR(lo.z() + hi.z(), 0, 1e-9);
  EXPECT_NEAR(shape::sagittal_plane(C, car.F, {}, "centred").offset, 0, 1e-3);
}

// (c) `shapekit deform` of (b), short schedule: the mesh is exactly mirror-symmetric about the plane found
// (recorded in the sidecar with the asymmetry, and named in the log), not about the box's centre; with
// --mirror-plane box it is symmetric about the box's centre.
TEST(SagittalPlane, SymmetricConversionMirrorsAboutTheFoundPlane) {
  shape::test::TempDir dir("sagittal");
  shape::ProceduralCar car = moved_car();
  add_side_box(car, 0.2);
  shape::write_obj(dir / "car.obj", car.V, car.F);
  Eigen::MatrixXd T;
  Eigen::MatrixXi TF;
  shape::load_template("", T, TF);
  const Eigen::VectorXi mirror = shape::mirror_map(T, TF).vertex;
  const double tol = 1e-12 * (car.V.colwise().maxCoeff() - car.V.colwise().minCoeff()).norm();
  for (const std::string mode : {"search", "box"}) {
    const auto run = shape::test::run_cli(
        "deform --cad '" + (dir / "car.obj").string() +
        "' --schedule 32:1e-4:15,64:2.5e-5:10 --views 16 --surface-weight "
        "0 --orientation-repair-rounds 0 --symmetry-min-mirror-iou 0 --threads 1 --mirror-plane " +
        mode + " --out '" + (dir / mode).string() + "'");
    ASSERT_EQ(run.status, 0) << run.output;
    EXPECT_NE(run.output.find("asymmetric CAD"), std::string::npos) << run.output;
    const nlohmann::json rec = read_json(dir / mode / "car.json");
    EXPECT_EQ(rec["parameters"]["mirror_plane"], mode);
    const auto plane = rec["quality"]["mirror_plane"].get<shape::SagittalPlane>();
    EXPECT_DOUBLE_EQ(rec["normalization"]["center"][0].get<double>(), plane.offset);
    if (mode == "search") {
      EXPECT_NEAR(plane.offset, kDx, 2e-3);
    } else {
      EXPECT_DOUBLE_EQ(plane.offset, plane.box_center);
      EXPECT_NEAR(plane.offset, kDx + 0.1, 1e-9);
    }
    EXPECT_GT(plane.far_share, shape::kNotableFarShare);
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    shape::read_mesh(dir / mode / "car.obj", V, F);
    ASSERT_EQ(V.rows(), T.rows());
    double worst = 0;
    for (Eigen::Index i = 0; i < V.rows(); ++i) {
      worst = std::max(worst, std::abs((V(mirror(i), 0) - plane.offset) + (V(i, 0) - plane.offset)));
      EXPECT_NEAR(V(mirror(i), 1), V(i, 1), tol);
    }
    // .obj keeps 17 significant digits: exact up to the way back to metres.
    EXPECT_LE(worst, tol) << mode;
    const double other = mode == "search" ? plane.box_center : kDx;
    EXPECT_GT(shape::mirror_asymmetry(V, mirror, other), 0.01) << mode;
  }
}

// (d) Errors name the file.
TEST(SagittalPlane, ErrorsNameTheFile) {
  const shape::ProceduralCar car = moved_car();
  const auto expect_error = [](const auto& call, const std::string& part) {
    try {
      call();
      ADD_FAILURE() << "no error (" << part << ")";
    } catch (const shape::Error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("'thing.stl'"), std::string::npos) << m;
      EXPECT_NE(m.find(part), std::string::npos) << m;
    }
  };
  Eigen::MatrixXd V = car.V;
  V(3, 1) = NAN;
  expect_error([&] { shape::sagittal_plane(V, car.F, {}, "thing.stl"); }, "not finite");
  Eigen::MatrixXi F = car.F;
  F(0, 0) = static_cast<int>(car.V.rows());
  expect_error([&] { shape::sagittal_plane(car.V, F, {}, "thing.stl"); }, "out of range");
  expect_error([&] { shape::sagittal_plane(car.V, Eigen::MatrixXi(0, 3), {}, "thing.stl"); },
               "positive area");
  // A model flat in x is no error: it is its own mirror image about its plane.
  Eigen::MatrixXd flat = car.V;
  flat.col(0).setConstant(0.25);
  const shape::SagittalPlane f = shape::sagittal_plane(flat, car.F, {}, "thing.stl");
  EXPECT_EQ(f.offset, 0.25);
  EXPECT_NEAR(f.distance, 0, 1e-12);
  for (int k = 0; k < 7; ++k) {
    shape::SagittalPlaneOptions o;
    if (k == 0) o.samples = 0;
    if (k == 1) o.keep = 0;
    if (k == 2) o.search = 1.5;
    if (k == 3) o.scan_steps = 2;
    if (k == 4) o.tolerance = 0;
    if (k == 5) o.far_threshold = NAN;
    if (k == 6) o.scan_samples = 0;
    expect_error([&] { shape::sagittal_plane(car.V, car.F, o, "thing.stl"); }, "bad options");
  }
  expect_error([&] { shape::sagittal_plane_at(car.V, car.F, INFINITY, {}, "thing.stl"); }, "not finite");
  EXPECT_THROW(nlohmann::json("middle").get<shape::MirrorPlane>(), shape::Error);
}
