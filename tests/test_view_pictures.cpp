// The pictures of `shapekit eval --view-pictures` (libshape/report/view_pictures.h): each pixel's colour
// says which mesh covers it, the views are the evaluation's worst, worst first, and stand upright.
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "libshape/core/error.h"
#include "libshape/eval/evaluate_conversion.h"
#include "libshape/eval/evaluate_set.h"
#include "libshape/eval/silhouette_iou.h"
#include "libshape/io/write_mesh.h"
#include "libshape/report/view_pictures.h"
#include "test_support.h"

namespace {

using Eigen::MatrixXd;
using Eigen::MatrixXi;
namespace fs = std::filesystem;

shape::EvalOptions options() {
  shape::EvalOptions o;
  o.views = 12;
  o.resolution = 96;
  o.visibility_views = 20;
  o.mesh_samples = 500;
  o.cad_candidates = 2000;
  return o;
}

bool is(const shape::Image& img, int x, int y, shape::Rgb c) {
  const size_t i = (static_cast<size_t>(y) * img.width + x) * 3;
  return img.rgb[i] == c.r && img.rgb[i + 1] == c.g && img.rgb[i + 2] == c.b;
}

long count(const shape::Image& img, shape::Rgb c) {
  long n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += is(img, x, y, c);
  return n;
}

std::vector<shape::ViewIoU> views_of(const MatrixXd& V, const MatrixXi& F, const MatrixXd& cadV,
                                     const MatrixXi& cadF) {
  std::vector<shape::ViewIoU> views;
  shape::evaluate_conversion(cadV, cadF, V, F, options(), &views);
  return views;
}

TEST(SilhouettePixels, AreWhatTheOverlapsCount) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  const MatrixXd shifted = V.rowwise() + Eigen::RowVector3d(0.3, 0.1, 0.4);
  const shape::EvalOptions o = options();
  const auto cameras = shape::cameras_around(shape::cad_framing(V, F), o.views, o);
  const auto overlaps = shape::silhouette_overlaps(shifted, F, V, F, cameras, o.resolution);
  for (size_t v = 0; v < cameras.size(); ++v) {
    shape::SilhouetteOverlap counted;
    for (const auto p : shape::silhouette_pixels(shifted, F, V, F, cameras[v], o.resolution)) {
      counted.both += p == shape::SilhouettePixel::Both;
      counted.only_a += p == shape::SilhouettePixel::OnlyA;
      counted.only_b += p == shape::SilhouettePixel::OnlyB;
    }
    EXPECT_EQ(counted.both, overlaps[v].both) << v;
    EXPECT_EQ(counted.only_a, overlaps[v].only_a) << v;
    EXPECT_EQ(counted.only_b, overlaps[v].only_b) << v;
    EXPECT_GT(overlaps[v].only_a, 0) << v;
    EXPECT_GT(overlaps[v].only_b, 0) << v;
  }
  EXPECT_THROW(shape::silhouette_pixels(V, F, V, F, cameras[0], 0), shape::Error);
  EXPECT_THROW(shape::silhouette_pixels(V.leftCols(2), F, V, F, cameras[0], 8), shape::Error);
  EXPECT_THROW(shape::silhouette_overlaps(V, F, V, F, cameras, 0), shape::Error);
  EXPECT_THROW(shape::silhouette_overlaps(V, F, V, F, {}, 8), shape::Error);
}

TEST(ViewPictures, ColoursSayWhichMeshCoversEachPixel) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  const shape::EvalOptions o = options();
  const auto same = shape::worst_views_picture(V, F, V, F, o, views_of(V, F, V, F), 3);
  EXPECT_EQ(same.width, 3 * o.resolution + 2 * 4);
  EXPECT_EQ(same.height, o.resolution);
  EXPECT_GT(count(same, shape::kViewBoth), 0);
  EXPECT_EQ(count(same, shape::kViewMeshOnly), 0);
  EXPECT_EQ(count(same, shape::kViewCadOnly), 0);
  // A mesh around the CAD is too fat (red only); one inside it misses pixels (blue only).
  const MatrixXd fat = 1.1 * V, thin = 0.9 * V;
  const auto too_fat = shape::worst_views_picture(fat, F, V, F, o, views_of(fat, F, V, F), 3);
  EXPECT_GT(count(too_fat, shape::kViewMeshOnly), 0);
  EXPECT_EQ(count(too_fat, shape::kViewCadOnly), 0);
  const auto too_thin = shape::worst_views_picture(thin, F, V, F, o, views_of(thin, F, V, F), 3);
  EXPECT_EQ(count(too_thin, shape::kViewMeshOnly), 0);
  EXPECT_GT(count(too_thin, shape::kViewCadOnly), 0);
  // Every view when more are asked for than there are.
  EXPECT_EQ(shape::worst_views_picture(V, F, V, F, o, views_of(V, F, V, F), 100).width,
            o.views * o.resolution + (o.views - 1) * 4);
}

TEST(ViewPictures, WorstViewsFirstEachAsItsOwnPicture) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  const shape::EvalOptions o = options();
  std::vector<shape::ViewIoU> views(3);
  for (int k = 0; k < 3; ++k) views[k].view = k;
  views[0].iou = 0.9, views[1].iou = 0.5, views[2].iou = 0.7, views[2].azimuth_deg = 1;
  const MatrixXd thin = 0.9 * V;
  const auto two = shape::worst_views_picture(thin, F, V, F, o, views, 2);
  const auto only1 = shape::worst_views_picture(thin, F, V, F, o, {views[1]}, 1);
  const auto only2 = shape::worst_views_picture(thin, F, V, F, o, {views[2]}, 1);
  ASSERT_EQ(two.width, 2 * o.resolution + 4);
  const int r = o.resolution;
  long differ1 = 0, differ2 = 0;
  for (int y = 0; y < r; ++y)
    for (int x = 0; x < r; ++x)
      for (int c = 0; c < 3; ++c) {
        differ1 += two.rgb[(static_cast<size_t>(y) * two.width + x) * 3 + c] !=
                   only1.rgb[(static_cast<size_t>(y) * r + x) * 3 + c];
        differ2 += two.rgb[(static_cast<size_t>(y) * two.width + r + 4 + x) * 3 + c] !=
                   only2.rgb[(static_cast<size_t>(y) * r + x) * 3 + c];
      }
  EXPECT_EQ(differ1, 0);  // view 1 (IoU 0.5) first, then view 2 (0.7); view 0 (0.9) left out
  EXPECT_EQ(differ2, 0);
  for (int y = 0; y < r; ++y) EXPECT_TRUE(is(two, r + 1, y, shape::kViewGap));
}

TEST(ViewPictures, ModelsStandOnTheirWheels) {
  // A CAD with a box on its roof (−y in the canonical frame, the ground at +y) that the mesh lacks: seen
  // from the sides, the missing box is drawn above the body, in the top half of each picture.
  MatrixXd V, cadV, boxV;
  MatrixXi F, cadF, boxF;
  shape::test::car_ellipsoid(V, F);
  shape::test::box({0.3, 0.3, 0.5}, boxV, boxF);
  boxV.col(1).array() -= 0.9;
  cadV.resize(V.rows() + boxV.rows(), 3);
  cadV << V, boxV;
  cadF.resize(F.rows() + boxF.rows(), 3);
  cadF << F, boxF.array() + static_cast<int>(V.rows());
  const shape::EvalOptions o = options();
  int sides = 0;
  for (const shape::ViewIoU& w : views_of(V, F, cadV, cadF)) {
    if (std::abs(w.elevation_deg) > 30) continue;
    ++sides;
    const auto img = shape::worst_views_picture(V, F, cadV, cadF, o, {w}, 1);
    double rows = 0;
    long n = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        if (is(img, x, y, shape::kViewCadOnly)) rows += y, ++n;
    ASSERT_GT(n, 0) << "view " << w.view;
    EXPECT_LT(rows / n, 0.5 * img.height) << "view " << w.view;
  }
  EXPECT_GT(sides, 2);
}

TEST(ViewPictures, RefusesWhatCannotBePictured) {
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  const shape::EvalOptions o = options();
  const auto views = views_of(V, F, V, F);
  EXPECT_THROW(shape::worst_views_picture(V, F, V, F, o, views, 0), shape::Error);
  EXPECT_THROW(shape::worst_views_picture(V, F, V, F, o, {}, 1), shape::Error);
  shape::ViewIoU beyond;
  beyond.view = o.views;
  EXPECT_THROW(shape::worst_views_picture(V, F, V, F, o, {beyond}, 1), shape::Error);
  shape::EvalOptions bad = o;
  bad.resolution = 0;
  EXPECT_THROW(shape::worst_views_picture(V, F, V, F, bad, views, 1), shape::Error);
  // Too large a picture is refused before anything is allocated or rendered.
  shape::EvalOptions huge = o;
  huge.resolution = 8192;
  try {
    shape::worst_views_picture(V, F, V, F, huge, views, 2);
    FAIL() << "no throw";
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("fewer views"), std::string::npos) << e.what();
  }
}

TEST(ViewPictures, OnePicturePerEvaluatedCar) {
  shape::test::TempDir dir("view-pictures");
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  shape::write_obj(dir / "cad.obj", V, F);
  shape::write_obj(dir / "half.obj", 0.5 * V, F);
  std::ofstream(dir / "broken.obj") << "v 0 0 0\nf 1 2 3\n";
  const std::vector<shape::MeshPair> pairs = {{"a", dir / "cad.obj", dir / "half.obj"},
                                              {"b", dir / "cad.obj", dir / "broken.obj"}};
  const auto cars = shape::evaluate_pairs(pairs, 1.8, options(), 1, {}, true);
  const auto written = shape::write_worst_view_pictures(cars, 1.8, options(), dir / "pictures", 2);
  ASSERT_EQ(written.size(), 1u);
  EXPECT_EQ(written[0], dir / "pictures" / "a.png");
  std::ifstream png(written[0], std::ios::binary);
  std::string magic(8, '\0');
  png.read(magic.data(), 8);
  EXPECT_EQ(magic, "\x89PNG\r\n\x1a\n");
  EXPECT_FALSE(fs::exists(dir / "pictures" / "b.png"));
  // Without per-view records there is nothing to choose the views from.
  const auto plain = shape::evaluate_pairs(pairs, 1.8, options(), 1);
  try {
    shape::write_worst_view_pictures(plain, 1.8, options(), dir / "pictures", 2);
    FAIL() << "no throw";
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("half.obj"), std::string::npos) << e.what();
  }
}

TEST(EvalCli, ViewPictures) {
  shape::test::TempDir dir("eval-view-pictures");
  MatrixXd V;
  MatrixXi F;
  shape::test::car_ellipsoid(V, F);
  fs::create_directory(dir / "cad");
  fs::create_directory(dir / "meshes");
  shape::write_obj(dir / "cad" / "alpha.obj", V, F);
  shape::write_obj(dir / "meshes" / "alpha.obj", 0.9 * V, F);
  const std::string base = "eval --cad '" + (dir / "cad").string() + "' --meshes '" +
                           (dir / "meshes").string() + "' --views 12 --samples 500";
  auto r = shape::test::run_cli(base + " --view-pictures '" + (dir / "pictures").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "pictures" / "alpha.png"));
  EXPECT_NE(r.output.find("1 view pictures"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("false-negative share"), std::string::npos) << r.output;  // not --per-view
  // Too large a picture is refused before the evaluation (nothing written).
  r = shape::test::run_cli(base + " --res 8192 --view-picture-count 2 --view-pictures '" +
                           (dir / "big").string() + "' --json '" + (dir / "big.json").string() + "'");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("fewer views"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "big.json"));
  EXPECT_FALSE(fs::exists(dir / "big"));
  r = shape::test::run_cli(base + " --view-picture-count 2");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--view-pictures"), std::string::npos) << r.output;
}

}  // namespace
