// Preprocessing of a CAD model before conversion: the canonical frame (stated and detected axes, units),
// clean-up (welding, degenerate and duplicate faces), decimation, and the CLI's frame options.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "libshape/core/error.h"
#include "libshape/eval/point_mesh_distance.h"
#include "libshape/io/read_mesh.h"
#include "libshape/mesh/canonical_frame.h"
#include "libshape/mesh/clean_cad.h"
#include "libshape/mesh/close_holes.h"
#include "libshape/mesh/decimate_mesh.h"
#include "libshape/mesh/mesh_info.h"
#include "libshape/mesh/prepare_cad.h"
#include "libshape/render/camera.h"
#include "libshape/render/rasterize_faces.h"
#include "libshape/synth/procedural_car.h"
#include "libshape/synth/thin_part_shapes.h"
#include "libshape/template/spherified_cube.h"
#include "test_support.h"

namespace {

// The 24 proper rotations that permute and flip axes.
std::vector<Eigen::Matrix3d> axis_rotations() {
  std::vector<Eigen::Matrix3d> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int s = 0; s < 8; ++s) {
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) R(r, p[r]) = (s >> r & 1) ? -1 : 1;
      if (R.determinant() > 0) out.push_back(R);
    }
  return out;
}

}  // namespace

TEST(CanonicalFrame, ParsesAxesAndUnitsAndRejectsBadOnes) {
  EXPECT_EQ(shape::parse_axis("+z", "t").str(), "+z");
  EXPECT_EQ(shape::parse_axis("-Y", "t").str(), "-y");
  EXPECT_EQ(shape::parse_axis("x", "t").str(), "+x");
  for (const char* bad : {"", "w", "+", "++x", "x+", "-xy"})
    EXPECT_THROW(shape::parse_axis(bad, "t"), shape::Error);
  EXPECT_DOUBLE_EQ(shape::unit_to_metres("mm", "t"), 0.001);
  EXPECT_DOUBLE_EQ(shape::unit_to_metres("ft", "t"), 0.3048);
  EXPECT_THROW(shape::unit_to_metres("furlong", "t"), shape::Error);
  auto message = [](const shape::FrameOptions& o) {
    try {
      shape::check_frame_options(o, "'car.obj'");
    } catch (const shape::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  shape::FrameOptions o;
  EXPECT_EQ(message(o), "");
  o.up = "+z", o.front = "-z";
  EXPECT_NE(message(o).find("same axis"), std::string::npos);
  EXPECT_NE(message(o).find("car.obj"), std::string::npos);
  o = {};
  o.length = 0.0, o.unit = "yd";
  EXPECT_NE(message(o).find("bad unit 'yd'"), std::string::npos);
  o = {};
  o.length = -4;
  EXPECT_NE(message(o).find("--length"), std::string::npos);
  o.length = NAN;
  EXPECT_NE(message(o).find("--length"), std::string::npos);
  o.length = 4, o.unit = "m";
  EXPECT_NE(message(o).find("not both"), std::string::npos);
}

TEST(CanonicalFrame, DetectsTheUpAxisOfRotatedScaledProceduralCars) {
  // Procedural cars are in ApolloCar3D's frame; each rotated by all 24 axis rotations and scaled to
  // millimetres must come back with the roof at −y, the length along z and the width along x.
  std::mt19937_64 rng(11);
  const shape::CarBody bodies[] = {shape::CarBody::Sedan, shape::CarBody::Hatchback, shape::CarBody::SUV,
                                   shape::CarBody::Pickup};
  double worst_margin = 1;
  for (const auto body : bodies) {
    const shape::ProceduralCar car = shape::make_procedural_car(body, "car", rng);
    for (const Eigen::Matrix3d& R : axis_rotations()) {
      const Eigen::MatrixXd V = 1000.0 * car.V * R.transpose();  // p' = 1000 R p
      shape::FrameOptions o;
      o.unit = "mm";
      o.center = true;
      const shape::CanonicalFrame f = shape::canonical_frame(V, car.F, o, "synth");
      EXPECT_EQ(f.up_source, "detected");
      // The composed map canonical ← CAD ← ApolloCar3D frame: y and the length axis exact, front/back free.
      const Eigen::Matrix3d M = f.rotation * R;
      EXPECT_TRUE(M.row(1).isApprox(Eigen::RowVector3d(0, 1, 0))) << "rotation\n" << R << "\ngot\n" << M;
      EXPECT_NEAR(std::abs(M(2, 2)), 1.0, 1e-12);
      EXPECT_NEAR(std::abs(M(0, 0)), 1.0, 1e-12);
      EXPECT_DOUBLE_EQ(f.scale, 0.001);
      worst_margin = std::min(worst_margin, f.up_margin);
      Eigen::MatrixXd C;
      shape::apply_frame(f, V, C);
      EXPECT_LT((C.colwise().maxCoeff() + C.colwise().minCoeff()).norm(), 1e-9);  // centred
      EXPECT_NEAR((C.colwise().maxCoeff() - C.colwise().minCoeff()).maxCoeff(),
                  (car.V.colwise().maxCoeff() - car.V.colwise().minCoeff()).maxCoeff(), 1e-9);
    }
  }
  std::cout << "smallest margin of the up detection: " << worst_margin << "\n";
  EXPECT_GT(worst_margin, 0.1);
}

TEST(CanonicalFrame, StatedAxesAndLengthWin) {
  std::mt19937_64 rng(2);
  const shape::ProceduralCar car = shape::make_procedural_car(shape::CarBody::Sedan, "car", rng);
  // A Z-up, X-forward CAD frame (as many DCC tools export): x' = z, y' = −x... built from a rotation.
  Eigen::Matrix3d R;  // rows: CAD axes in terms of the ApolloCar3D frame
  R << 0, 0, 1,       // CAD x = front
      -1, 0, 0,       // CAD y = −width
      0, -1, 0;       // CAD z = up (Apollo −y)
  const Eigen::MatrixXd V = car.V * R.transpose();
  shape::FrameOptions o;
  o.up = "+z", o.front = "+x", o.length = 9.0;
  const shape::CanonicalFrame f = shape::canonical_frame(V, car.F, o, "cad");
  EXPECT_EQ(f.up_source, "stated");
  EXPECT_EQ(f.front_source, "stated");
  EXPECT_EQ(f.length_source, "stated");
  EXPECT_TRUE((f.rotation * R).isApprox(Eigen::Matrix3d::Identity())) << f.rotation * R;
  Eigen::MatrixXd C;
  shape::apply_frame(f, V, C);
  EXPECT_NEAR(C.col(2).maxCoeff() - C.col(2).minCoeff(), 9.0, 1e-9);
  // The record round-trips, and a broken one is refused naming the file.
  const shape::CanonicalFrame g = shape::canonical_frame_from_json(nlohmann::json(f), "cad.json");
  EXPECT_EQ(g.rotation, f.rotation);
  EXPECT_EQ(g.scale, f.scale);
  EXPECT_EQ(g.translation, f.translation);
  EXPECT_EQ(nlohmann::json(g), nlohmann::json(f));
  nlohmann::json bad = nlohmann::json(f);
  bad["rotation"][0][0] = 2.0;
  try {
    shape::canonical_frame_from_json(bad, "cad.json");
    ADD_FAILURE() << "a non-rotation was accepted";
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cad.json"), std::string::npos);
  }
  bad.erase("scale");
  EXPECT_THROW(shape::canonical_frame_from_json(bad, "cad.json"), shape::Error);
}

TEST(CanonicalFrame, WithoutGroundContactKeepsTheCADAxes) {
  // A plain box has no wheels: no direction scores apart from the others, so the CAD's axes are kept
  // (the length along z as given) and the record says the up was ambiguous.
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(6, V, F);
  V.col(0) *= 0.9, V.col(1) *= 0.7, V.col(2) *= 2.2;
  const shape::CanonicalFrame f = shape::canonical_frame(V, F, {}, "box.obj");
  EXPECT_EQ(f.up_source, "ambiguous");
  EXPECT_LT(f.up_margin, 0.05);
  EXPECT_TRUE(f.identity_rotation()) << f.rotation;
  EXPECT_NE(shape::describe(f).find("state --up"), std::string::npos);
}

TEST(CanonicalFrame, TheWidthIsTheAxisTheCADIsSymmetricAcross) {
  // The procedural aircraft's 4 m wingspan is (with its fuselage) its longest extent; it is mirror-symmetric across the span,
  // not across the fuselage, so the fuselage is the length, in its own frame and turned a quarter about
  // its up axis (the span along z). The motorbike and the spoiler car are longest along their length and
  // symmetric across their width: the two rules agree.
  Eigen::Matrix3d yaw;  // p' = yaw p: x → z, z → −x
  yaw << 0, 0, -1, 0, 1, 0, 1, 0, 0;
  for (const shape::ThinPartShape& s : shape::make_thin_part_shapes())
    for (const bool turned : {false, true}) {
      const Eigen::MatrixXd V = turned ? Eigen::MatrixXd(s.V * yaw.transpose()) : s.V;
      const shape::CanonicalFrame f = shape::canonical_frame(V, s.F, {}, s.name);
      // The composed map canonical ← CAD ← the shape's own frame: its length axis z becomes canonical z.
      const Eigen::Matrix3d M = turned ? Eigen::Matrix3d(f.rotation * yaw) : f.rotation;
      EXPECT_NEAR(std::abs(M(2, 2)), 1.0, 1e-12)
          << s.name << (turned ? " turned" : "") << ": " << shape::describe(f);
      EXPECT_NEAR(std::abs(M(1, 1)), 1.0, 1e-12) << s.name << ": " << shape::describe(f);
      // The aircraft's span and fuselage are both 4 m long: the extent rule takes the first axis, x, which
      // is the span in the shape's own frame (the symmetry rule corrects it) and the fuselage turned.
      const bool corrected = s.name == "thin-aircraft" && !turned;
      EXPECT_EQ(f.length_source, corrected ? "symmetry" : "detected") << s.name;
      const int width = turned ? 2 : 0, length = turned ? 0 : 2;
      EXPECT_LT(f.mirror_asymmetry[width], 0.0025) << s.name;
      EXPECT_GT(f.mirror_far_share[length], 0.1) << s.name;
      EXPECT_EQ(f.mirror_asymmetry[1], -1) << s.name;  // the up axis is not measured
      if (corrected)
        EXPECT_NE(shape::describe(f).find("mirror-symmetric across x"), std::string::npos)
            << shape::describe(f);
    }
  // The figures are part of the record and survive it; a stated --front measures nothing.
  const shape::ThinPartShape aircraft = shape::make_thin_part_shapes()[0];
  const shape::CanonicalFrame f = shape::canonical_frame(aircraft.V, aircraft.F, {}, "a.obj");
  const shape::CanonicalFrame g = shape::canonical_frame_from_json(nlohmann::json(f), "a.json");
  EXPECT_EQ(g.mirror_asymmetry, f.mirror_asymmetry);
  EXPECT_EQ(g.mirror_far_share, f.mirror_far_share);
  EXPECT_EQ(g.length_source, "symmetry");
  nlohmann::json old = nlohmann::json(f);
  old.erase("mirror_asymmetry"), old.erase("mirror_far_share");  // a record written before 0.7
  EXPECT_EQ(shape::canonical_frame_from_json(old, "a.json").mirror_asymmetry[0], -1);
  shape::FrameOptions o;
  o.front = "+z";
  const shape::CanonicalFrame h = shape::canonical_frame(aircraft.V, aircraft.F, o, "a.obj");
  EXPECT_EQ(h.length_source, "stated");
  EXPECT_EQ(h.mirror_asymmetry, (std::array<double, 3>{-1, -1, -1}));
}

TEST(CanonicalFrame, ApolloCar3DKeepsTheIdentityRotation) {
  SHAPEKIT_REQUIRE_SHARED();
  int cars = 0;
  double worst = 1;
  double width_asym = 0, width_far = 0, length_asym = 1, length_far = 1;
  std::string worst_car;
  for (const auto& e : std::filesystem::directory_iterator(shape::test::apollo_dir() / "car_models_json")) {
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    shape::read_mesh(e.path(), V, F);
    const shape::CanonicalFrame f = shape::canonical_frame(V, F, {}, e.path().string());
    EXPECT_TRUE(f.identity_rotation())
        << e.path() << ": " << shape::describe(f) << "; scores " << nlohmann::json(f)["up_scores"].dump();
    EXPECT_EQ(f.translation, Eigen::Vector3d::Zero()) << e.path();  // the origin the poses refer to
    if (f.up_margin < worst) worst = f.up_margin, worst_car = e.path().stem().string();
    EXPECT_EQ(f.length_source, "detected") << e.path();  // the symmetry rule agrees with the extent
    width_asym = std::max(width_asym, f.mirror_asymmetry[0]),
    width_far = std::max(width_far, f.mirror_far_share[0]);
    length_asym = std::min(length_asym, f.mirror_asymmetry[2]),
    length_far = std::min(length_far, f.mirror_far_share[2]);
    ++cars;
  }
  EXPECT_EQ(cars, 79);
  std::cout << "smallest up-detection margin on ApolloCar3D: " << worst << " (" << worst_car << ")\n"
            << "mirror asymmetry / far share across the width at most " << width_asym << " / " << width_far
            << ", across the length at least " << length_asym << " / " << length_far << "\n";
}

namespace {

// An axis-aligned box as a 12-triangle soup with its corners split per face (36 vertices), half extents h,
// centred at c.
void split_box(const Eigen::Vector3d& h, const Eigen::Vector3d& c, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  Eigen::MatrixXd P(8, 3);
  for (int i = 0; i < 8; ++i)
    P.row(i) << c.x() + (i & 1 ? h.x() : -h.x()), c.y() + (i & 2 ? h.y() : -h.y()),
        c.z() + (i & 4 ? h.z() : -h.z());
  const int T[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  V.resize(36, 3);
  F.resize(12, 3);
  for (int f = 0; f < 12; ++f)
    for (int k = 0; k < 3; ++k) V.row(3 * f + k) = P.row(T[f][k]), F(f, k) = 3 * f + k;
}

}  // namespace

TEST(CleanCad, WeldsSplitVerticesAndDropsDegenerateAndDuplicateFaces) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  split_box({1, 0.5, 2}, Eigen::Vector3d::Zero(), V, F);
  // Noise far below the tolerance on the split copies; a back-to-back copy of two faces, an exact copy of
  // one, a collapsed face, an unreferenced vertex.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-1e-9, 1e-9);
  for (int i = 0; i < V.rows(); ++i)
    for (int k = 0; k < 3; ++k) V(i, k) += jitter(rng);
  const long n = V.rows();
  Eigen::MatrixXd V2(n + 1, 3);
  V2 << V, Eigen::RowVector3d(9, 9, 9);
  Eigen::MatrixXi F2(F.rows() + 4, 3);
  F2 << F, F(0, 0), F(0, 2), F(0, 1), F(5, 2), F(5, 1), F(5, 0), F(7, 0), F(7, 1), F(7, 2), F(3, 0), F(3, 0),
      F(3, 1);
  Eigen::MatrixXd CV;
  Eigen::MatrixXi CF;
  shape::CleanReport r;
  shape::clean_cad(V2, F2, 1e-6, CV, CF, r);
  EXPECT_EQ(r.input_faces, 16);
  EXPECT_EQ(r.welded_vertices, 36 - 8);
  EXPECT_EQ(r.duplicate_faces, 3);
  EXPECT_EQ(r.degenerate_faces, 1);
  EXPECT_EQ(r.unreferenced_vertices, 1);
  EXPECT_EQ(CV.rows(), 8);
  EXPECT_EQ(CF.rows(), 12);
  const shape::MeshInfo info = shape::mesh_info(CV, CF);
  EXPECT_TRUE(info.closed);
  EXPECT_EQ(info.genus.value_or(-1), 0);
  // Tolerance 0 welds identical coordinates only: the jittered copies stay apart.
  shape::clean_cad(V2, F2, 0.0, CV, CF, r);
  EXPECT_EQ(r.welded_vertices, 0);
  EXPECT_EQ(r.duplicate_faces, 3);  // the copies use the same vertex rows as their originals
  EXPECT_THROW(shape::clean_cad(V2, F2, -1.0, CV, CF, r), shape::Error);
  Eigen::MatrixXi bad = F2;
  bad(0, 0) = 99;
  EXPECT_THROW(shape::clean_cad(V2, bad, 1e-6, CV, CF, r), shape::Error);
}

TEST(DecimateMesh, MeetsTheFaceBudgetAndStaysCloseToTheSurface) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(30, V, F);  // 6·30²·2 = 10800 faces on the unit sphere
  Eigen::MatrixXd DV;
  Eigen::MatrixXi DF;
  shape::DecimateReport r;
  shape::decimate_mesh(V, F, 1000, DV, DF, r);
  EXPECT_EQ(r.input_faces, F.rows());
  EXPECT_EQ(r.non_manifold_faces, 0);
  EXPECT_LE(DF.rows(), 1000);
  EXPECT_GT(DF.rows(), 900);
  EXPECT_TRUE(shape::mesh_info(DV, DF).closed);
  EXPECT_LT(shape::point_mesh_distances(DV, V, F).maxCoeff(), 0.01);   // vertices stay on the sphere
  EXPECT_LT(shape::point_mesh_distances(V, DV, DF).maxCoeff(), 0.03);  // and the sphere near the result
  // A face OpenMesh refuses (a third face on an edge) is kept as it is.
  Eigen::MatrixXd V3(V.rows() + 1, 3);
  V3 << V, Eigen::RowVector3d(0, 0, 3);
  Eigen::MatrixXi F3(F.rows() + 1, 3);
  F3 << F, F(0, 0), F(0, 1), static_cast<int>(V.rows());
  shape::decimate_mesh(V3, F3, 1000, DV, DF, r);
  EXPECT_EQ(r.non_manifold_faces, 1);
  EXPECT_LE(DF.rows(), 1000);
  EXPECT_NEAR(DV.col(2).maxCoeff(), 3.0, 1e-12);
  // At or under the budget: a copy.
  shape::decimate_mesh(V, F, F.rows(), DV, DF, r);
  EXPECT_EQ(DF, F);
  EXPECT_THROW(shape::decimate_mesh(V, F, 3, DV, DF, r), shape::Error);
}

TEST(PrepareCad, DecimatesAboveTheBudgetAndRecordsWhatItDid) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::make_spherified_cube(25, V, F);
  V.col(2) *= 2.0;  // an ellipsoid 2 × 2 × 4 in centimetres, up stated
  V *= 100.0;
  shape::PrepareOptions o;
  o.frame.up = "+y", o.frame.unit = "cm";
  o.max_faces = 3000;
  Eigen::MatrixXd PV;
  Eigen::MatrixXi PF;
  const shape::CadPreparation p = shape::prepare_cad(V, F, o, "ellipsoid.ply", PV, PF);
  EXPECT_LE(PF.rows(), 3000);
  EXPECT_EQ(p.decimate.input_faces, F.rows());
  EXPECT_NEAR(PV.col(2).maxCoeff(), 2.0, 0.02);  // metres, front +z kept
  EXPECT_EQ(p.frame.front_source, "assumed");
  EXPECT_EQ(p.frame.rotation.row(1), Eigen::RowVector3d(0, -1, 0));  // up +y → the canonical −y
  const nlohmann::json j = p;
  EXPECT_EQ(j["decimate"]["output_faces"].get<long>(), PF.rows());
  EXPECT_EQ(j["frame"]["unit"], "cm");
  o.max_faces = 2;
  try {
    shape::prepare_cad(V, F, o, "ellipsoid.ply", PV, PF);
    ADD_FAILURE() << "a face budget of 2 was accepted";
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("ellipsoid.ply"), std::string::npos);
  }
  // Degenerate geometry: all vertices at one point.
  o.max_faces = 0;
  const Eigen::MatrixXd P = Eigen::MatrixXd::Ones(V.rows(), 3);
  EXPECT_THROW(shape::prepare_cad(P, F, o, "point.ply", PV, PF), shape::Error);
  // A flat model (a sheet of zero height, then one just thinner than the limit) is refused, naming the
  // file; one just thicker is accepted.
  Eigen::MatrixXd sheet = V;
  for (const double height : {0.0, 0.999 * shape::kMinThickness * 400}) {
    sheet.col(1) = V.col(1) * (height / 200);  // V spans 200 (cm) in y, 400 in z
    try {
      shape::prepare_cad(sheet, F, o, "sheet.ply", PV, PF);
      ADD_FAILURE() << "a sheet of height " << height << " was accepted";
    } catch (const shape::Error& e) {
      EXPECT_NE(std::string(e.what()).find("sheet.ply': the model is flat"), std::string::npos) << e.what();
    }
  }
  sheet.col(1) = V.col(1) * (1.001 * shape::kMinThickness * 400 / 200);
  EXPECT_NO_THROW(shape::prepare_cad(sheet, F, o, "sheet.ply", PV, PF));
}

TEST(FrameCli, BadFrameOptionsGetOneLineErrors) {
  shape::test::TempDir dir("frame-cli");
  {
    std::ofstream obj(dir / "car.obj");
    obj << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 2\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n";
  }
  const std::string base = "deform --cad '" + (dir / "car.obj").string() + "' --out '" +
                           (dir / "out").string() + "' --iters 1 --views 2 --res 8 --surface-weight 0 ";
  struct Case {
    const char* args;
    const char* expect;
  } cases[] = {{"--up +w", "bad axis '+w'"},
               {"--up +z --front -z", "same axis"},
               {"--unit yd", "bad unit 'yd'"},
               {"--length 0 --unit mm", ""},
               {"--length -3", "--length: value -3 not in [0, 1e+06]"},
               {"--length 4 --unit mm", "not both"}};
  for (const auto& c : cases) {
    const auto r = shape::test::run_cli(base + c.args);
    if (*c.expect == '\0') {  // --length 0 means "not stated": accepted
      EXPECT_EQ(r.status, 0) << c.args << ": " << r.output;
      std::filesystem::remove_all(dir / "out");
      continue;
    }
    EXPECT_NE(r.status, 0) << c.args;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "out" / "car.obj")) << c.args;
  }
  // A stated frame is recorded in the sidecar and named on stderr.
  const auto ok = shape::test::run_cli(base + "--up +y --front +z --unit cm");
  ASSERT_EQ(ok.status, 0) << ok.output;
  EXPECT_NE(ok.output.find("frame: up +y (stated)"), std::string::npos) << ok.output;
  const auto frame = shape::sidecar_frame(dir / "out" / "car.obj");
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->scale, 0.01);
  EXPECT_EQ(frame->up, "+y");
}

TEST(CloseHoles, OpenShellsNoLongerLetTheCamerasSeeThrough) {
  // A 4 × 1.5 × 1.8 box shell on a 0.1 m grid with a window opening through both side walls (x = ±0.9):
  // seen from the side, the silhouette has a hole; closed, it has none.
  std::vector<Eigen::RowVector3d> P;
  std::vector<Eigen::Vector3i> T;
  auto quad = [&](Eigen::RowVector3d a, Eigen::RowVector3d b, Eigen::RowVector3d c, Eigen::RowVector3d d) {
    const int i = static_cast<int>(P.size());
    P.insert(P.end(), {a, b, c, d});
    T.push_back({i, i + 1, i + 2});
    T.push_back({i, i + 2, i + 3});
  };
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 15; ++j) {
      const double z0 = -2 + 0.1 * i, z1 = z0 + 0.1, y0 = -0.75 + 0.1 * j, y1 = y0 + 0.1;
      if (i >= 8 && i < 30 && j >= 1 && j < 6) continue;  // the window
      for (double x : {-0.9, 0.9}) quad({x, y0, z0}, {x, y1, z0}, {x, y1, z1}, {x, y0, z1});
    }
  for (double y : {-0.75, 0.75}) quad({-0.9, y, -2}, {0.9, y, -2}, {0.9, y, 2}, {-0.9, y, 2});
  for (double z : {-2.0, 2.0}) quad({-0.9, -0.75, z}, {0.9, -0.75, z}, {0.9, 0.75, z}, {-0.9, 0.75, z});
  Eigen::MatrixXd V(static_cast<int>(P.size()), 3);
  Eigen::MatrixXi F(static_cast<int>(T.size()), 3);
  for (size_t i = 0; i < P.size(); ++i) V.row(static_cast<int>(i)) = P[i];
  for (size_t i = 0; i < T.size(); ++i) F.row(static_cast<int>(i)) = T[i].transpose();
  Eigen::MatrixXd WV, HV;
  Eigen::MatrixXi WF, HF;
  shape::CleanReport clean;
  shape::clean_cad(V, F, 1e-6, WV, WF, clean);
  shape::CloseHolesReport r;
  shape::close_holes(WV, WF, 200, HV, HF, r);
  // The two window loops close; the box's own seams (top, bottom and end quads meet the side grids in
  // T-junctions) are loops too, far longer than 200 corners or through vertices of more boundary edges.
  EXPECT_GE(r.closed, 2);
  EXPECT_EQ(r.added_faces, HF.rows() - WF.rows());
  // Seen from the side, through the window: background pixels inside the silhouette before, none after.
  const shape::Camera cam = shape::look_at_camera(8.0, 0.0, 90.0, 20.0);  // on the +x axis
  auto covered_at_window = [&](const Eigen::MatrixXd& X, const Eigen::MatrixXi& Y) {
    const shape::FaceBuffer b = shape::rasterize_faces(shape::project_to_pixels(X, cam, 64, 64), Y, 64, 64);
    int n = 0;
    for (int p = 0; p < 64 * 64; ++p) n += b.face[p] >= 0;
    return n;
  };
  EXPECT_GT(covered_at_window(HV, HF), covered_at_window(WV, WF) + 50);
  EXPECT_THROW(shape::close_holes(WV, WF, 2, HV, HF, r), shape::Error);
}
