#pragma once
// The report's interactive WebGL viewer (docs/inspect.md): a folder of static files that opens from disk
// (file://) with no server and no network.
//
//   REPORT/viewer.html             the page: Overview, Clusters, Modes, Landmarks, Conversions
//   REPORT/viewer/viewer.js, .css  its script and style (data/viewer/, compiled into libshape)
//   REPORT/viewer/three.min.js     three.js r111 and its OrbitControls, copied from Debian's libjs-three
//   REPORT/viewer/OrbitControls.js (three_dir below); REPORT/viewer/three-copyright: Debian's copyright file
//   REPORT/data/index.js           the whole bundle's small facts: clusters, cars (the manifest's figures,
//                                  flipped faces and self-intersecting pairs counted here, overview
//                                  coordinates), keypoints (names, top-T vertex table, confidence, pairs),
//                                  the template's faces, the problems
//   REPORT/data/cluster_K.js       cluster K's mean shape and PCA basis
//   REPORT/data/car_I.js           car I (manifest order): converted mesh, per-vertex distance to the CAD's
//                                  outer surface, flipped and self-intersecting faces, the CAD mesh
//
// A page opened from file:// may not read files with fetch or XMLHttpRequest, but it may run scripts: each
// data file is a script that calls SK.receive(key, object), loaded when a view first needs it (one car at a
// time), so a bundle of thousands of cars opens as fast as its index. Arrays are little-endian binary
// (Float32 coordinates, Uint32 indices) in base64 strings. Coordinates are the bundle's: the CAD frame
// (x width, y height pointing down, z length), metres; the page turns the car upright by a rotation of π
// about z, the static pictures' convention (render_mesh.h).
#include <filesystem>
#include <string>
#include <vector>

#include "libshape/pipeline/records.h"
#include "libshape/runtime/shape_basis.h"

namespace shape {

struct ViewerOptions {
  // Folder holding three.min.js and examples/js/controls/OrbitControls.js. Empty: $SHAPEKIT_THREE_DIR when
  // set, else the folder found when libshape was configured (/usr/share/javascript/three on Debian).
  std::filesystem::path three_dir;
  // The CAD's outer surface for the distance colours: cameras and their resolution; 0 takes the
  // evaluation's (the manifest's params.eval). Fewer make a report of thousands of cars quicker to write, at
  // the price of colours that no longer match the evaluation's figures exactly.
  int outer_views = 0;
  int outer_resolution = 0;
};

struct ViewerSummary {
  int car_files = 0;      // cars with a converted mesh on disk, each one data/car_I.js
  int cars_with_cad = 0;  // of those, the cars whose CAD file was there (distances, overlay)
  std::filesystem::path three_dir;
  // The CAD's outer surface for the distance colours: cameras and their resolution; 0 takes the
  // evaluation's (the manifest's params.eval). Fewer make a report of thousands of cars quicker to write, at
  // the price of colours that no longer match the evaluation's figures exactly.
  int outer_views = 0;
  int outer_resolution = 0;
};

// The folder three.js is copied from (ViewerOptions::three_dir's rule). Throws shape::Error naming the folder
// when three.min.js or OrbitControls.js is not in it.
std::filesystem::path find_three_js(const std::filesystem::path& three_dir);

// Writes the viewer of `bundle` into `out`, every file atomically. `manifest` is the bundle's complete
// manifest.json (landmarks present), `basis` ShapeBasis::load of the bundle, `problems` what bundle_problems found (shown on the
// page). A car whose conversion failed or whose converted mesh is missing gets no data file; a car whose CAD file is missing gets its
// mesh and flipped and self-intersecting faces, without distances or overlay. Distances to the CAD's outer
// surface use the outer surface of the bundle's evaluation (eval/evaluate_conversion.h, the manifest's
// params.eval: same cameras, resolution and depth tolerance, unless options say otherwise); flipped faces
// are against the manifest's template. Throws shape::Error naming the file when the manifest has no
// landmarks, three.js is not found (find_three_js), a converted
// mesh or CAD file or the template cannot be read or has the wrong vertex count, kpts_mapping.npy cannot be
// read, an outer-surface option is negative, or a file cannot be written.
ViewerSummary write_viewer(const std::filesystem::path& bundle, const Manifest& manifest,
                           const ShapeBasis& basis, const std::vector<std::string>& problems,
                           const std::filesystem::path& out, const ViewerOptions& options = {});

}  // namespace shape
