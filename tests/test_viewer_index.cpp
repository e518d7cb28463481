// The record of the viewer's data/index.js (report/viewer_index.h): the keys the page reads, null for
// numbers not measured and values absent, and a refusal of per-car arrays of different lengths.
#include <limits>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/report/viewer_index.h"

namespace {

using nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::set<std::string> keys(const json& j) {
  std::set<std::string> k;
  for (const auto& [key, value] : j.items()) k.insert(key);
  return k;
}

shape::ViewerIndex two_cars() {
  shape::ViewerIndex i;
  i.bundle = "/b";
  i.vertices = 3;
  i.faces = "AAAAAAEAAAACAAAA";
  shape::ViewerCluster c;
  c.index = 0;
  c.components = 1;
  c.sigma = {0.1};
  c.members = {0};
  c.variance_ratio = {0.9};
  c.loo_mm = kNaN;
  i.clusters = {c};
  i.cars.name = {"a", "b"};
  i.cars.cluster = {0, std::nullopt};
  i.cars.iou = {0.9, kNaN};
  i.cars.chamfer_mm = {3.5, kNaN};
  i.cars.loo_mm = {kNaN, kNaN};
  i.cars.flipped_faces = {2, std::nullopt};
  i.cars.self_intersections = {std::nullopt, std::nullopt};
  i.cars.file = {true, false};
  i.cars.xy = {0.5, -0.25, kNaN, kNaN};
  i.overview.variance_ratio = {0.7, 0.2};
  i.keypoints.names = {"k0"};
  i.keypoints.landmark = {1};
  i.keypoints.top = {{{1, 5}, {2, 3}}};
  i.keypoints.votes = {5};
  i.keypoints.margin = {2};
  i.keypoints.cars_labelled = {4};
  i.keypoints.confidence = {kNaN};
  i.keypoints.flip_pairs = {{0, 0}};
  i.problems = {"a problem"};
  return i;
}

// The keys viewer.js reads (data/viewer/viewer.js): a key renamed or dropped here breaks the page.
TEST(ViewerIndex, KeySets) {
  const json j = two_cars();
  EXPECT_EQ(keys(j), (std::set<std::string>{"format", "bundle", "version", "created", "frame", "vertices", "faces",
                                            "clusters", "cars", "overview", "keypoints", "problems"}));
  EXPECT_EQ(j["format"], "shapekit-viewer 1");
  EXPECT_EQ(keys(j["clusters"][0]),
            (std::set<std::string>{"index", "components", "sigma", "members", "variance_ratio", "loo_mm"}));
  EXPECT_EQ(keys(j["cars"]), (std::set<std::string>{"name", "cluster", "iou", "chamfer_mm", "loo_mm",
                                                    "flipped_faces", "self_intersections", "file", "xy"}));
  EXPECT_EQ(keys(j["overview"]), (std::set<std::string>{"method", "variance_ratio"}));
  EXPECT_EQ(keys(j["keypoints"]), (std::set<std::string>{"names", "landmark", "top", "votes", "margin",
                                                         "cars_labelled", "confidence", "flip_pairs"}));
}

TEST(ViewerIndex, NotMeasuredAndAbsentAreNull) {
  const json j = two_cars();
  EXPECT_TRUE(j["clusters"][0]["loo_mm"].is_null());
  EXPECT_EQ(j["cars"]["iou"], json::parse("[0.9, null]"));
  EXPECT_EQ(j["cars"]["cluster"], json::parse("[0, null]"));
  EXPECT_EQ(j["cars"]["flipped_faces"], json::parse("[2, null]"));
  EXPECT_EQ(j["cars"]["xy"], json::parse("[0.5, -0.25, null, null]"));
  EXPECT_EQ(j["cars"]["file"], json::parse("[true, false]"));
  EXPECT_TRUE(j["keypoints"]["confidence"][0].is_null());
  EXPECT_EQ(j["keypoints"]["top"], json::parse("[[[1, 5], [2, 3]]]"));
  // The text a browser parses: no NaN literal anywhere.
  EXPECT_EQ(j.dump().find("NaN"), std::string::npos);
}

TEST(ViewerIndex, RefusesPerCarArraysOfDifferentLengths) {
  shape::ViewerIndex i = two_cars();
  i.cars.iou.pop_back();
  EXPECT_THROW(json(i).dump(), shape::Error);
  i = two_cars();
  i.cars.xy.pop_back();
  EXPECT_THROW(json(i).dump(), shape::Error);
}

}  // namespace
