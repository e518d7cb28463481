#pragma once
// Landmark reprojection error: each car's landmark vertex, projected with the annotated pose, against the
// annotated 2D keypoint — the measure by which a landmark table is judged (held out or in sample).
#include <vector>

#include "libshape/io/annotations.h"
#include "libshape/landmarks/car_meshes.h"
#include "libshape/landmarks/landmark_map.h"

namespace shape {

struct LandmarkError {
  int cars = 0;         // cars measured
  long long count = 0;  // (car, labelled keypoint) pairs measured
  double median_px = 0, mean_px = 0;
  double within_5pct = 0;  // fraction of pairs with error ≤ 5 % of the car's bbox size (max(w, h))
  std::vector<double> keypoint_mean_px;  // per keypoint, NaN where no car labelled it
  std::vector<int> keypoint_count;       // pairs per keypoint
};

// Measures `landmarks` (kNumCarKeypoints vertex ids) on `cars` (drawable, see select_drawable_cars).
// A keypoint whose landmark is −1 must be labelled by none of the cars. Throws shape::Error when
// `landmarks` has the wrong size, an id is out of range of the meshes, a labelled keypoint has no landmark,
// or a car's model has no mesh or its landmark lies behind the camera.
LandmarkError landmark_reprojection_error(const std::vector<int>& landmarks, const CarMeshes& meshes,
                                          const std::vector<CarAnnotation>& cars, const Intrinsics& K);

// The same for landmarks given as a map L (kNumCarKeypoints × n, landmark_map.h: vertices or surface
// points): keypoint k's landmark on a car is L.row(k)·V. Throws shape::Error when L is not
// kNumCarKeypoints × the meshes' vertex count, a labelled keypoint's row is empty, or as above.
LandmarkError landmark_reprojection_error(const LandmarkMap& L, const CarMeshes& meshes,
                                          const std::vector<CarAnnotation>& cars, const Intrinsics& K);

}  // namespace shape
