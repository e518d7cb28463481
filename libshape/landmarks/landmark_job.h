#pragma once
// The whole landmark step as one call (what `shapekit landmarks` and the pipeline run): read the car table,
// intrinsics and annotations, load the meshes, split the images, vote, measure, and write
// `out`/kpts_mapping/kpts_mapping.npy and `out`/landmarks.json; with surface points on (the default), also fit
// each landmark's surface point on the voting cars (surface_points.h), measure it next to the vertex, and write
// `out`/kpts_mapping/surface_points.json (SurfacePointsRecord).
//
// Split: "all" votes on every usable car and measures in sample only; "a" votes on the images of part a
// (image_split.h) and measures on part b, "b" the other way round. A reference table (e.g. GSNet's own
// kpts_mapping.npy on GSNet's meshes) is measured on exactly the cars our table is measured on: the held-out
// cars, or all cars for "all"; where reference meshes are given, only cars drawable with both mesh sets count.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "libshape/io/annotations.h"
#include "libshape/landmarks/correspondence.h"
#include "libshape/landmarks/landmark_error.h"
#include "libshape/landmarks/landmarks_record.h"
#include "libshape/landmarks/robust_vote.h"
#include "libshape/landmarks/vote_landmarks.h"

namespace shape {

struct LandmarkJob {
  std::filesystem::path meshes, annotations, models, intrinsics, out;
  double scale = 1.0;  // multiplies mesh coordinates (1/0.35 for GSNet's release)
  VoteOptions vote;
  RobustVoteOptions robust;                // rejection of implausible annotations before the vote counts
  SurfacePointOptions surface;             // the landmarks' refinement to surface points
  std::string split = "all";               // "all", "a" or "b"
  std::filesystem::path reference;         // optional landmark table to measure side by side
  std::filesystem::path reference_meshes;  // its meshes (empty: `meshes`)
  double reference_scale = 0;              // their scale (0: `scale`)
};

struct LandmarkJobResult {
  LandmarkVote vote;
  std::vector<int> landmarks;
  int cars_read = 0, cars_voting = 0, cars_measured = 0;  // cars_voting: after rejection
  RobustVote robust;                       // its vote is `vote`; kept = the voting cars, rejected and why
  InputIssues issues;                      // skipped inputs, ours and the reference meshes'
  LandmarkError in_sample;                 // our landmarks on the voting cars
  std::optional<LandmarkError> held_out;   // our landmarks on the other part (split a or b)
  std::optional<LandmarkError> reference;  // the reference table on the measured cars
  std::optional<SurfacePointFit> surface;  // with surface points on
  std::optional<LandmarkError> surface_in_sample, surface_held_out;  // the surface points, as the vertices
  CorrespondenceSpread correspondence;            // per keypoint, over the voting cars' models
  std::vector<std::vector<int>> shared_vertices;  // groups of keypoints whose landmark is one vertex
  std::filesystem::path kpts_mapping_file, landmarks_json_file;
  std::filesystem::path surface_points_file;  // empty with surface points off
  LandmarksRecord record;                     // what landmarks.json holds
};

// Runs the job. Bad cars are skipped and counted (InputIssues); throws shape::Error on unreadable inputs
// (the readers' errors), an unknown split, no usable car to vote with or to measure on, a keypoint without
// any vote (no table can be written), a write failure, or as fit_surface_points.
LandmarkJobResult run_landmark_job(const LandmarkJob& job);

}  // namespace shape
