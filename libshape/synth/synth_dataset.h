#pragma once
// `shapekit synth`: a small procedural CAD set with synthetic keypoint annotations, written in ApolloCar3D's
// layout and formats so that every other command reads it exactly as it reads the real data:
//
//   DIR/car_models_json/NAME.json   procedural cars (libshape/synth/procedural_car.h): `car_type`,
//                                   `vertices` (metres), `faces` (1-based)
//   DIR/car_models.csv              id,name,category,category_id
//   DIR/camera_intrinsic.json       a 3384 × 2710 pinhole camera
//   DIR/keypoints_vote.json         COCO layout: every car seen `instances_per_car` times from random
//                                   known poses, its 66 keypoints projected with render/pose_projection.h,
//                                   visibility from a depth test against the car's own mesh
//                                   (landmarks/visible_vertices.h), coordinates with Gaussian pixel noise
//   DIR/keypoints3d.json            the same 66 keypoints of every car in 3D, exact, in its CAD's frame
//                                   (landmarks/keypoints3d.h: `shapekit build --keypoints3d`)
//
// Bodies cycle through sedan, hatchback, SUV and pickup (synth_body), so the default dozen makes four groups
// of three, as many as GSNet's four clusters. Deterministic for a given seed (its own generator, no
// platform-dependent distributions). Every file is written atomically.
#include <filesystem>

#include "libshape/synth/procedural_car.h"

namespace shape {

struct SynthOptions {
  unsigned long long seed = 1;
  int cars = 12;
  int instances_per_car = 8;       // annotated views of each car
  int cars_per_image = 4;          // annotations share images, as street scenes do
  double keypoint_noise_px = 1.5;  // σ of the noise added to projected keypoints
};

struct SynthSummary {
  int cars = 0, images = 0, annotations = 0;
  long labelled_keypoints = 0;   // over all annotations
  long vertices = 0, faces = 0;  // over all cars
};

// The body type of car `index` of a set. Never throws.
CarBody synth_body(int index);

// Writes the set into `dir` (created when missing). Throws shape::Error on options out of range (cars < 1,
// instances_per_car < 1, cars_per_image < 1, negative or non-finite noise) or a file that cannot be written.
SynthSummary write_synth_dataset(const std::filesystem::path& dir, const SynthOptions& options = {});

}  // namespace shape
