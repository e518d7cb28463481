#pragma once
// The record of the viewer's data/index.js (report/write_viewer.h): the whole bundle's small facts, one
// struct with one to_json that write_viewer uses, so the file's keys are written in one place. The page
// reads it as `SK.receive("index", <this JSON>)`. Conventions of core/json_util.h: a number that is not
// finite (not measured) and an absent value are null. Arrays named "base64" below are little-endian binary
// in base64 strings (write_viewer.h).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace shape {

struct ViewerCluster {
  int index = 0, components = 0;
  std::vector<double> sigma;           // per component: √variance, metres
  std::vector<int> members;            // indices into ViewerCars (manifest order)
  std::vector<double> variance_ratio;  // per component
  double loo_mm = 0;                   // the members' mean leave-one-out error; NaN when none was measured
};

// One entry per car of the manifest, in its order (xy: two per car).
struct ViewerCars {
  std::vector<std::string> name;
  std::vector<std::optional<int>> cluster;                    // absent: not clustered
  std::vector<double> iou, chamfer_mm, loo_mm;                // NaN: not measured
  std::vector<std::optional<long long>> flipped_faces;        // absent: no mesh file
  std::vector<std::optional<long long>> self_intersections;   // absent: no mesh file, or not a manifold
  std::vector<bool> file;                                     // whether data/car_I.js was written
  std::vector<double> xy;                                     // overview coordinates; NaN without a mesh
};

struct ViewerOverview {
  std::string method;                  // how xy was computed, in words
  std::vector<double> variance_ratio;  // of the (up to two) components behind xy
};

struct ViewerKeypoints {
  std::vector<std::string> names;
  std::vector<int> landmark;                              // the landmark vertex of each keypoint
  std::vector<std::vector<std::array<long long, 2>>> top;  // per keypoint its (vertex, votes), best first
  std::vector<long long> votes, margin;
  std::vector<int> cars_labelled;
  std::vector<double> confidence;
  std::vector<std::array<int, 2>> flip_pairs;  // left/right keypoint pairs
};

struct ViewerIndex {
  std::string format = "shapekit-viewer 1";
  std::string bundle, version, created;
  std::string frame;  // the coordinates' frame and unit, in words
  int vertices = 0;
  std::string faces;  // base64 Uint32, the template's faces (3 per face)
  std::vector<ViewerCluster> clusters;
  ViewerCars cars;
  ViewerOverview overview;
  ViewerKeypoints keypoints;
  std::vector<std::string> problems;  // bundle_problems' findings, shown on the page
};

void to_json(nlohmann::json& j, const ViewerCluster& c);
void to_json(nlohmann::json& j, const ViewerOverview& o);
void to_json(nlohmann::json& j, const ViewerKeypoints& k);
// Throws shape::Error when the per-car arrays differ in length (xy: twice the cars).
void to_json(nlohmann::json& j, const ViewerCars& c);
void to_json(nlohmann::json& j, const ViewerIndex& i);

}  // namespace shape
