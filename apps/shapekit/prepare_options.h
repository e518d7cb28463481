#pragma once
// The CAD-preparation options `deform` and `build` share (libshape/mesh/prepare_cad.h): the CAD set's
// axes and unit, and the face budget above which it is decimated; and the conversion's mirror plane.
#include <CLI/CLI.hpp>

#include "apps/shapekit/validators.h"

#include "libshape/mesh/prepare_cad.h"

namespace shapekit {

inline void add_prepare_options(CLI::App& app, shape::PrepareOptions& p) {
  app.add_option("--up", p.frame.up,
                 "the CAD set's up axis, +x -x +y -y +z -z (default: detected from the ground contact)");
  app.add_option("--front", p.frame.front,
                 "the CAD set's front axis (default: the longest extent, its + end taken as the front)");
  app.add_option("--unit", p.frame.unit, "the CAD set's unit: m, cm, mm, in, ft (default: m)");
  app.add_option("--length", p.frame.length,
                 "rescale each model so that its length is this many metres (instead of --unit)")
      ->check(shapekit::finite_range(0, 1e6));  // 0: not stated
  app.add_flag("--center", p.frame.center,
               "move each model's origin to its bounding-box centre in height and length and to its sagittal "
               "(mirror) plane in width (default: keep the CAD's origin, to which pose annotations refer)");
  app.add_option("--max-faces", p.max_faces,
                 "decimate a CAD model above this many faces after clean-up (0: never)")
      ->capture_default_str()
      ->check(shapekit::int_range(0, 2000000000));
  app.add_option("--close-holes", p.close_holes,
                 "close open shells (window holes): fill boundary loops of up to N corners (0: off)")
      ->capture_default_str()
      ->check(shapekit::int_range(0, 1000000));
}

// `deform` and `build`: where a symmetric conversion's mirror plane goes (DeformOptions::mirror_plane).
inline void add_mirror_plane_option(CLI::App& app, std::string& mirror_plane) {
  app.add_option("--mirror-plane", mirror_plane,
                 "symmetric conversion's mirror plane: search (the CAD's sagittal plane, robust to one-sided "
                 "parts) or box (the bounding box's centre in x)")
      ->capture_default_str()
      ->check(CLI::IsMember({"search", "box"}));
}

// `deform` and `build`: below which CAD mirror agreement a symmetric conversion runs again without symmetry
// (DeformOptions::symmetry_min_cad_mirror_iou; `floor` holds its default going in).
inline void add_symmetry_floor_option(CLI::App& app, double& floor) {
  app.add_option("--symmetry-min-mirror-iou", floor,
                 "a CAD whose mirror agreement (quality.cad_mirror_iou) comes out below this is converted "
                 "again without symmetry, and that result kept (0: never)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
}

}  // namespace shapekit
