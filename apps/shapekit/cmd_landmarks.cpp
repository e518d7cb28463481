// shapekit landmarks: choose the 66 landmark vertices by nearest-neighbour projection voting on annotated
// street images (libshape/landmarks/landmark_job.h), write kpts_mapping.npy and landmarks.json.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/io/check_writable.h"
#include "libshape/landmarks/landmark_job.h"

namespace {

struct Options {
  shape::LandmarkJob job;
  std::string direction = "keypoint";
  bool no_visibility = false;
  bool trust_all = false;
  bool no_surface_points = false;
};

void print_error(const char* label, const shape::LandmarkError& e) {
  std::printf("  %-22s %5d cars %6lld pairs  median %7.2f px  mean %7.2f px  within 5%% bbox %5.1f%%\n",
              label, e.cars, e.count, e.median_px, e.mean_px, 100.0 * e.within_5pct);
}

shapekit::Command cmd(
    "landmarks",
    "Choose the 66 landmark vertices by projection voting on annotated images (kpts_mapping.npy)",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("--meshes", o->job.meshes, "folder of converted meshes: <name>.obj or <id>.obj")
          ->required();
      app.add_option("--annotations", o->job.annotations, "COCO-layout keypoints (keypoints_vote.json)")
          ->required();
      app.add_option("--models", o->job.models, "car_models.csv")->required();
      app.add_option("--intrinsics", o->job.intrinsics, "camera_intrinsic.json")->required();
      app.add_option("--out", o->job.out, "output folder (kpts_mapping/kpts_mapping.npy, landmarks.json)")
          ->required();
      app.add_option("--top", o->job.vote.top, "candidates kept per keypoint")
          ->default_val(10)
          ->check(shapekit::int_range(1, 100000));
      app.add_option("--scale", o->job.scale,
                     "mesh coordinates × S = metres (GSNet's release: 2.857142857142857)")
          ->default_val(1.0)
          ->check(shapekit::finite_range(0, 1e6, true));
      app.add_option(
             "--direction", o->direction,
             "keypoint: each keypoint votes for its nearest vertex; vertex: each vertex votes for its "
             "nearest keypoint (the paper's wording)")
          ->check(CLI::IsMember({"keypoint", "vertex"}))
          ->default_val("keypoint");
      app.add_flag("--no-visibility", o->no_visibility, "let occluded vertices vote too (no z-buffer test)");
      app.add_option("--depth-tolerance", o->job.vote.depth_tolerance,
                     "metres behind the z-buffer still visible")
          ->default_val(0.05)
          ->check(shapekit::finite_range(0, 1e6));
      app.add_option(
             "--split", o->job.split,
             "all: vote on every image; a / b: vote on that half of the images (SplitMix64(image id) & 1), "
             "measure on the other")
          ->check(CLI::IsMember({"all", "a", "b"}))
          ->default_val("all");
      app.add_flag("--trust-all", o->trust_all,
                   "let every annotation vote (no rejection of implausible poses, landmarks/robust_vote.h)");
      app.add_option("--max-tilt", o->job.robust.max_tilt_deg,
                     "reject cars whose up axis is more than this many degrees from the camera's")
          ->default_val(45.0)
          ->check(shapekit::finite_range(0, 180));
      app.add_option("--outlier-factor", o->job.robust.reprojection_factor,
                     "reject cars whose relative reprojection error is above F × the set's median")
          ->default_val(4.0)
          ->check(shapekit::finite_range(0, 1e6, true));
      app.add_flag(
          "--no-surface-points", o->no_surface_points,
          "keep the landmarks at their vertices (no surface_points.json, landmarks/surface_points.h)");
      app.add_option("--surface-rings", o->job.surface.rings,
                     "surface points: search faces within this many edges of the voted vertex")
          ->default_val(2)
          ->check(shapekit::int_range(0, 100));
      app.add_option("--surface-subdivisions", o->job.surface.subdivisions,
                     "surface points: barycentric grid step 1/S on each face")
          ->default_val(12)
          ->check(shapekit::int_range(1, 1000));
      app.add_option("--surface-truncation", o->job.surface.truncation_px,
                     "surface points: per-car cost cap in pixels (truncated L1)")
          ->default_val(20.0)
          ->check(shapekit::finite_range(0, 1e6, true));
      app.add_option("--reference", o->job.reference,
                     "landmark table to measure on the same cars (GSNet's npy)");
      app.add_option("--reference-meshes", o->job.reference_meshes,
                     "the reference table's meshes (default --meshes)");
      app.add_option("--reference-scale", o->job.reference_scale, "their scale (default --scale)")
          ->check(shapekit::finite_range(0, 1e6, true));
      return [o] {
        o->job.vote.direction = o->direction == "vertex" ? shape::VoteDirection::VertexToKeypoint
                                                         : shape::VoteDirection::KeypointToVertex;
        o->job.vote.visibility = !o->no_visibility;
        o->job.robust.enabled = !o->trust_all;
        o->job.surface.enabled = !o->no_surface_points;
        shape::check_writable_folder(o->job.out);
        const shape::LandmarkJobResult r = shape::run_landmark_job(o->job);
        const size_t shown = std::min<size_t>(r.issues.messages.size(), 10);
        for (size_t i = 0; i < shown; ++i) std::cerr << "warning: " << r.issues.messages[i] << "\n";
        if (r.issues.messages.size() > shown)
          std::cerr << "warning: ... and " << r.issues.messages.size() - shown
                    << " more (landmarks.json lists 50)\n";
        for (const auto& [reason, n] : r.issues.counts)
          std::printf("skipped %d car(s): %s\n", n, reason.c_str());
        for (const auto& [reason, n] : r.robust.counts)
          std::printf("rejected %d car(s): %s\n", n, reason.c_str());
        std::printf("cars: %d read, %d voting, %d measured; vertices visible %lld of %lld\n", r.cars_read,
                    r.cars_voting, r.cars_measured, r.vote.vertices_visible, r.vote.vertices_projected);
        std::printf("reprojection error of the landmarks:\n");
        print_error("in sample", r.in_sample);
        if (r.held_out) print_error("held out", *r.held_out);
        if (r.reference) print_error(r.held_out ? "reference, held out" : "reference", *r.reference);
        if (r.surface_in_sample) print_error("surface, in sample", *r.surface_in_sample);
        if (r.surface_held_out) print_error("surface, held out", *r.surface_held_out);
        std::printf("keypoints sharing a landmark vertex: %zu group(s)\n", r.shared_vertices.size());
        std::printf(
            "correspondence: %lld (keypoint, model) pairs, own vertex vs landmark mean %.1f mm, median "
            "%.1f mm, same vertex %.1f%%\n",
            r.correspondence.pairs, r.correspondence.mean_mm_all, r.correspondence.median_mm_all,
            100.0 * r.correspondence.agreement);
        std::printf("wrote %s\nwrote %s\n", r.kpts_mapping_file.string().c_str(),
                    r.landmarks_json_file.string().c_str());
        if (!r.surface_points_file.empty()) std::printf("wrote %s\n", r.surface_points_file.string().c_str());
        return 0;
      };
    });

}  // namespace
