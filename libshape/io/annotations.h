#pragma once
// ApolloCar3D's image annotations: camera_intrinsic.json and the COCO-layout keypoints_vote.json (66 semantic
// keypoints per car with its 6-DoF pose; ../shared/data/apollocar3d/README.md states the formats).
//
// Two kinds of bad input are kept apart. A file whose structure is wrong (not JSON, no `images` /
// `annotations` arrays, a field of the wrong type, duplicate ids) cannot be read safely: shape::Error. A
// single car whose data is unusable (keypoints not 66 × 3, an unknown model id, a bad pose or bbox, an image
// of the wrong size or none at all) is skipped and recorded in an InputIssues log, because the other cars are still
// good evidence; callers report the counts and refuse when nothing usable remains.
#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "libshape/core/car_keypoints.h"
#include "libshape/core/car_pose.h"
#include "libshape/core/intrinsics.h"
#include "libshape/io/car_models.h"

namespace shape {

// Skipped inputs, counted by reason ("bad keypoints", "unknown model id", ...), with one message each.
struct InputIssues {
  std::map<std::string, int> counts;
  std::vector<std::string> messages;

  void add(const std::string& reason, const std::string& message);
  int total() const;
};

struct ImageInfo {
  long long id = 0;
  std::string file_name;
  int width = 0, height = 0;
};

struct CarAnnotation {
  long long id = 0;        // the annotation's id
  long long image_id = 0;  // an ImageInfo::id
  int model_id = -1;       // the car model (car_models.csv `id`; the annotation's category_id)
  // Rows: keypoints; columns u, v (pixels, full resolution), visibility (2 = labelled, 0 = not labelled).
  Eigen::Matrix<double, kNumCarKeypoints, 3> keypoints;
  std::array<double, 4> bbox{};  // x, y, w, h in pixels
  CarPose pose;                  // meaningful only when has_pose
  bool has_pose = true;          // false for a file read with PoseField::Optional that has no `pose`

  bool labelled(int k) const { return keypoints(k, 2) > 0; }
  double bbox_size() const { return std::max(bbox[2], bbox[3]); }  // the PCK-style scale: max(w, h)
};

struct KeypointAnnotations {
  std::vector<ImageInfo> images;    // in file order
  std::vector<CarAnnotation> cars;  // the usable annotations, in file order
  InputIssues issues;               // what was skipped and why
};

// Reads camera_intrinsic.json: `fx`, `fy`, `cx`, `cy` (pixels) and `image_width`, `image_height`.
// Throws shape::Error naming the file on a missing/unreadable file, a missing or non-numeric key, fx/fy not
// positive, cx/cy not finite, or a non-positive image size.
Intrinsics read_camera_intrinsics(const std::filesystem::path& path);

// Whether an annotation must carry a `pose`: inference input (`shapekit fit`) has none.
enum class PoseField { Required, Optional };

// Reads keypoints_vote.json. A car is skipped (recorded in `issues`) when its keypoints are not 66 × 3 finite
// numbers with visibility 0, 1 or 2, its category_id is not an id of `models`, its pose is not 6 finite
// numbers, its bbox not 4 finite numbers with w, h > 0, its image_id names no image, or its image's size differs from `K`'s (the intrinsics would not
// apply). Throws shape::Error naming the file on a missing/unreadable file, malformed JSON, a missing
// `images`/`annotations` array, an entry missing a required field or holding the wrong type, or a duplicate
// image or annotation id. With PoseField::Optional an annotation without a `pose` key is read with
// has_pose = false (a `pose` that is present is checked as always).
KeypointAnnotations read_keypoint_annotations(const std::filesystem::path& path,
                                              const std::vector<CarModel>& models, const Intrinsics& K,
                                              PoseField pose_field = PoseField::Required);

}  // namespace shape
