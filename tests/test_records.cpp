// Typed records (pipeline/records.h and the option records beside each module): every record survives
// to_json → text → from_json unchanged, a missing key or an unknown enum name is an error rather than a
// default, and the conversion cache key changes with every PrepareOptions and DeformOptions field.
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/pipeline/build_bundle.h"
#include "libshape/pipeline/records.h"
#include "test_support.h"

namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// to_json, through text (what a file holds), from_json, to_json again: the two JSON texts are equal.
template <typename T>
void expect_round_trip(const T& value) {
  const std::string text = json(value).dump();
  const T back = json::parse(text).get<T>();
  EXPECT_EQ(json(back).dump(), text);
}

// Every key of the object `j` (not nested), removed one at a time, makes from_json<T> throw.
template <typename T>
void expect_every_key_required(const json& j) {
  for (const auto& [key, value] : j.items()) {
    json k = j;
    k.erase(key);
    EXPECT_ANY_THROW(k.get<T>()) << "missing '" << key << "' was accepted";
  }
}

shape::LandmarkError landmark_error() {
  shape::LandmarkError e;
  e.cars = 3;
  e.count = 17;
  e.median_px = 4.5;
  e.mean_px = 5.25;
  e.within_5pct = 0.75;
  e.keypoint_mean_px = {1.5, kNaN, 3};
  e.keypoint_count = {2, 0, 5};
  return e;
}

shape::ConversionRecord conversion_record() {
  shape::ConversionRecord c;
  c.input = "cad/a.json";
  c.output = "converted/a.obj";
  c.prepare.frame.up = "+z";
  c.prepare.max_faces = 5000;
  c.preparation.frame.scale = 0.01;
  c.preparation.frame.unit = "cm";
  c.preparation.clean.welded_vertices = 4;
  c.preparation.decimate.output_faces = 5000;
  c.preparation.clean_seconds = 0.5;
  c.parameters.views = 7;
  c.parameters.init = shape::DeformInit::Template;
  c.parameters.camera_angles = {Eigen::Vector3d(2.732, 30, 15)};
  c.stage_iou = {0.8, 0.9};
  c.stage_steps = {20, 17};
  c.normalization = {{0.1, -0.2, 0.3}, 0.25, "note"};
  c.losses = {0.1, 0.2, 0.3, 0.4, 1.0};
  c.surface_faces = 12;
  c.iterations = 40;
  c.seconds = 1.5;
  c.cpu_seconds = 1.25;
  c.quality = {0.9, true, 0L, 2, 3};
  c.quality.final_repair = {3, 5, 2, 1, 7, 2, 9, 14, 0.025};  // not clean: 2 pairs, 1 face left
  c.quality.clean_descent = {200, 37, 0.25, 0.125};
  c.thin_parts = true;
  c.runs = {{0, 0.9, true, false}, {1, 0.95, true, true}, {2, 0.97, false, false}};
  return c;
}

shape::LandmarksRecord landmarks_record() {
  shape::LandmarksRecord r;
  r.settings.vote.direction = shape::VoteDirection::VertexToKeypoint;
  r.settings.robust.max_tilt_deg = 30;
  r.settings.split = "a";
  r.settings.meshes = "m";
  r.rejected = {0.05, 1, {{"implausible tilt", 1}}, 0, {shape::RejectedCar{42, "implausible tilt", 170}}};
  r.correspondence = {"in words", 2, 12, 31.5, kNaN, 0.75};
  r.cars = {10, 5, 5, {{"missing mesh", 2}}};
  r.vertices = {1000, 600};
  r.error.in_sample = landmark_error();
  r.error.held_out = landmark_error();
  r.shared_vertices = {{1, 2}};
  shape::LandmarkKeypoint k;
  k.keypoint = 1;
  k.vertex = 33;
  k.votes = 9;
  k.margin = 4;
  k.runner_up = shape::LandmarkRunnerUp{34, 5};
  k.mean_reprojection_px = 2.5;
  k.held_out_mean_reprojection_px = kNaN;
  k.shares_vertex_with = {2};
  k.correspondence_mean_mm = 12.5;
  k.correspondence_median_mm = kNaN;
  k.correspondence_models = 3;
  r.keypoints = {k, shape::LandmarkKeypoint{}};
  r.warnings = {"w"};
  return r;
}

TEST(Records, RoundTrips) {
  expect_round_trip(shape::DeformOptions{});
  expect_round_trip(shape::reference_deform_options());
  expect_round_trip(shape::EvalOptions{});
  shape::ShapeEval e;
  e.iou = 0.9;
  e.self_intersections = 3;  // flipped_faces stays absent (null)
  expect_round_trip(e);
  shape::ClusterOptions c;
  c.k = 3;
  c.normalization = shape::ShapeNormalization::CenterScale;
  expect_round_trip(c);
  expect_round_trip(shape::PcaOptions{7, 0.5});
  expect_round_trip(landmark_error());
  expect_round_trip(landmarks_record());
  expect_round_trip(conversion_record());
  expect_round_trip(shape::CarLoo{1.5, kNaN, 3});
  shape::ClusterSummary s{1, 2, {"a", "b"}, 1, {0.1}, {1.0}, kNaN};
  expect_round_trip(s);

  shape::Manifest m;
  m.version = "1";
  m.format = shape::bundle_format(10);
  m.templ = {"(default)", "abc", 1352, 2700, "fff", shape::MirrorRecord{}};
  m.templ.mirror.symmetric = true;
  m.templ.mirror.map = {1, 0};
  m.inputs.models = {"m.csv", "def"};
  m.inputs.annotations = shape::InputFile{"a.json", "123"};
  m.params.cluster = c;
  m.params.landmarks = shape::LandmarkParams{};
  shape::CarRecord car;
  car.name = "a";
  car.conversion = conversion_record();
  car.evaluation = e;
  car.cluster = 1;
  car.loo = shape::CarLoo{1, 2, 3};
  shape::CarRecord failed;
  failed.name = "b";
  failed.status = shape::CarStatus::Failed;
  failed.error = "conversion failed: x";
  m.cars = {car, failed};
  m.clusters = {s};
  m.landmarks = landmarks_record();
  m.keypoints = shape::KeypointSummary{"vote", "names", "mirror", {{{0, 1}}}, {0.5, 1.0}, "keypoints.json"};
  m.files = {{"clusters.json", "00"}};
  m.timings = {{"total_s", 2.5}};
  m.run = {2, 1, 0, 0, 1};
  m.runtime = shape::RuntimeCheck{true, 4, 12, ""};
  expect_round_trip(m);
  EXPECT_EQ(json(m)["template"]["vertices"], 1352);
  EXPECT_EQ(json(m)["cars"][1]["status"], "failed");
  EXPECT_EQ(json(m)["format"]["kpts_mapping"]["shape"], json({66, 10, 2}));
  shape::Manifest transferred = m;
  transferred.landmarks.reset();
  transferred.landmarks_transfer = shape::LandmarkTransferRecord{"/bundle", "fff", *m.keypoints,
                                                                 json{{"shift_mm", {1.5, 2}}}, std::nullopt};
  expect_round_trip(transferred);
  EXPECT_TRUE(json(transferred)["landmarks_transfer"]["surface_points"].is_null());
  transferred.landmarks_transfer->surface_points =
      shape::CarriedSurfacePoints{"/bundle/kpts_mapping/surface_points.json", "abc"};
  expect_round_trip(transferred);

  shape::Manifest from_points = m;
  from_points.landmarks.reset();
  from_points.inputs.annotations.reset();
  from_points.inputs.keypoints3d = shape::InputFile{"/k3.json", "999"};
  shape::Keypoints3dRecord k3;
  k3.file = "/k3.json";
  k3.sha256 = "999";
  k3.frame_rule = shape::keypoints3d_frame_rule();
  k3.models = {"a"};
  k3.spacing_mm = 120.5;
  k3.confidence_rule = shape::keypoints3d_confidence_rule();
  k3.shared_vertices = {{3, 7}};
  k3.keypoints = {
      shape::Keypoint3dFigures{7, 12, 2, 1, shape::LandmarkRunnerUp{13, 1}, 3, 40.5, 30.25, 0.7, {3}}};
  k3.summary = *m.keypoints;
  from_points.landmarks_keypoints3d = k3;
  expect_round_trip(from_points);
  expect_every_key_required<shape::Keypoints3dRecord>(json(k3));
  expect_every_key_required<shape::Keypoint3dFigures>(json(k3.keypoints[0]));
}

// NaN ("not measured") is written as null and read back as NaN, in every record that holds one.
TEST(Records, NotMeasuredIsNull) {
  const json j = landmark_error();
  EXPECT_TRUE(j["keypoint_mean_px"][1].is_null());
  EXPECT_TRUE(std::isnan(j.get<shape::LandmarkError>().keypoint_mean_px[1]));
  EXPECT_TRUE(json(shape::CarLoo{1, kNaN, 3})["single_pca_mm"].is_null());
  EXPECT_TRUE(json(landmarks_record())["keypoints"][0]["held_out_mean_reprojection_px"].is_null());
  EXPECT_TRUE(json(landmarks_record())["error"]["reference"].is_null());
  EXPECT_TRUE(json(landmarks_record())["correspondence"]["median_mm"].is_null());
  EXPECT_TRUE(json(landmarks_record())["keypoints"][0]["correspondence_median_mm"].is_null());
}

// One spelling of each fact: LandmarkError's keys are the same wherever it is written (landmarks.json and
// the manifest embed the one record), and the vote direction has one name per value.
TEST(Records, OneSpelling) {
  const json j = landmark_error();
  std::set<std::string> keys;
  for (const auto& [k, v] : j.items()) keys.insert(k);
  EXPECT_EQ(keys, (std::set<std::string>{"cars", "count", "median_px", "mean_px", "within_5pct",
                                         "keypoint_mean_px", "keypoint_count"}));
  EXPECT_EQ(json(shape::VoteDirection::KeypointToVertex), "keypoint_to_vertex");
  EXPECT_EQ(json(shape::VoteDirection::VertexToKeypoint), "vertex_to_keypoint");
  EXPECT_EQ(json(landmarks_record())["settings"]["vote"]["direction"], "vertex_to_keypoint");
}

TEST(Records, MissingKeysAndUnknownNamesAreErrors) {
  expect_every_key_required<shape::DeformOptions>(json(shape::DeformOptions{}));
  expect_every_key_required<shape::EvalOptions>(json(shape::EvalOptions{}));
  expect_every_key_required<shape::LandmarkError>(json(landmark_error()));
  expect_every_key_required<shape::ConversionRecord>(json(conversion_record()));
  expect_every_key_required<shape::LandmarksRecord>(json(landmarks_record()));
  shape::Manifest m;
  expect_every_key_required<shape::Manifest>(json(m));
  expect_every_key_required<shape::CarRecord>(json(shape::CarRecord{}));
  expect_every_key_required<shape::PrepareOptions>(json(shape::PrepareOptions{}));
  expect_every_key_required<shape::CadPreparation>(json(shape::CadPreparation{}));

  json d = shape::DeformOptions{};
  d["init"] = "sphere";
  try {
    d.get<shape::DeformOptions>();
    ADD_FAILURE() << "an unknown init was accepted";
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("expected one of template, bounding_ellipsoid"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(json("keypoint-to-vertex").get<shape::VoteDirection>(), shape::Error);
  EXPECT_THROW(json("done").get<shape::CarStatus>(), shape::Error);
  json wrong = json(shape::EvalOptions{});
  wrong["views"] = "many";
  EXPECT_ANY_THROW(wrong.get<shape::EvalOptions>());
}

// Every leaf of T's record (json(base) flattened), changed on its own, gives a `key` other than base's, and
// the change is read back (so the field is really stored). The leaves come from the record itself, so a
// field added to it is covered without touching this test.
template <typename T>
void expect_every_leaf_changes_the_key(const T& base, const std::function<std::string(const T&)>& key) {
  const std::string base_key = key(base);
  const json flat = json(base).flatten();
  std::vector<std::string> init_names, plane_names;
  for (const auto& [value, name] : shape_json_enum_names(shape::DeformInit{})) init_names.push_back(name);
  for (const auto& [value, name] : shape_json_enum_names(shape::MirrorPlane{})) plane_names.push_back(name);
  for (const auto& [pointer, value] : flat.items()) {
    json changed = flat;
    if (value.is_boolean())
      changed[pointer] = !value.template get<bool>();
    else if (value.is_number_integer() || value.is_number_unsigned())
      changed[pointer] = value.template get<long long>() + 1;
    else if (value.is_number_float())
      changed[pointer] = value.template get<double>() * 2 + 1;
    else if (value.is_string() && pointer == "/init")
      changed[pointer] = value == init_names[0] ? init_names[1] : init_names[0];
    else if (value.is_string() && pointer == "/mirror_plane")
      changed[pointer] = value == plane_names[0] ? plane_names[1] : plane_names[0];
    else if (value.is_string())
      changed[pointer] = value.template get<std::string>() + "+x";
    else
      FAIL() << pointer << ": a leaf of unexpected type " << value.type_name();
    const T o = changed.unflatten().template get<T>();
    EXPECT_EQ(json(o).flatten()[pointer], changed[pointer]) << pointer << " is not read back";
    EXPECT_NE(key(o), base_key) << pointer << " does not reach the key";
  }
}

TEST(Records, EveryOptionChangesTheConversionKey) {
  shape::DeformOptions deform;
  deform.camera_angles = {Eigen::Vector3d(2.732, 30, 15)};  // an empty list would have no leaf
  deform.thin_stages = {{512, 2.5e-7, 50}};                 // nor would an empty stage list
  const shape::PrepareOptions prepare;
  ASSERT_GE(json(deform).flatten().size(), 25u);
  expect_every_leaf_changes_the_key<shape::DeformOptions>(deform, [&](const shape::DeformOptions& o) {
    return shape::conversion_key("cad", "templ", prepare, o);
  });
  expect_every_leaf_changes_the_key<shape::PrepareOptions>(prepare, [&](const shape::PrepareOptions& p) {
    return shape::conversion_key("cad", "templ", p, deform);
  });
  const std::string base_key = shape::conversion_key("cad", "templ", prepare, deform);
  EXPECT_EQ(shape::conversion_key("cad", "templ", prepare, deform), base_key);
  EXPECT_NE(shape::conversion_key("cad2", "templ", prepare, deform), base_key);
  EXPECT_NE(shape::conversion_key("cad", "templ2", prepare, deform), base_key);
}

TEST(Records, ReadManifestNamesTheFile) {
  shape::test::TempDir dir("records");
  try {
    shape::read_manifest(dir.path());
    ADD_FAILURE();
  } catch (const shape::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no manifest"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "manifest.json") << R"({"tool": "shapekit", "version": 3})";
  try {
    shape::read_manifest(dir.path());
    ADD_FAILURE();
  } catch (const shape::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find((dir / "manifest.json").string()), std::string::npos) << what;
    EXPECT_NE(what.find("not a valid build manifest"), std::string::npos) << what;
  }
}

}  // namespace
