#pragma once
// `shapekit inspect`: a static HTML report of a bundle that `shapekit build` wrote, with PNG pictures.
//
//   REPORT/index.html    tables (cluster sizes, explained variance, LOO errors, per-car metrics, landmark
//                        reprojection errors; GSNet's release beside ours where the build compared with it)
//   REPORT/img/*.png     per cluster: its members (shaded), the mean shape and its ±2σ sweeps along the first
//                        modes (mean + c·B from the bundle's .obj and .npy), the 66 landmarks on the mean shape,
//                        numbered and coloured by vote margin; per car: CAD silhouette over the converted
//                        mesh's silhouette from three views, with the IoU of each
//   REPORT/viewer.html   the interactive WebGL viewer and its files (write_viewer.h), unless options say not
//
// Every file is written atomically. The page marks on <body> how many of its pictures loaded
// (data-images-total, data-images-broken) and shows a warning when one did not.
#include <filesystem>
#include <string>
#include <vector>

#include "libshape/report/write_viewer.h"

namespace shape {

struct ReportOptions {
  int modes = 3;          // ±2σ sweeps for the first `modes` components of each cluster
  int thumb_width = 240;  // gallery pictures (height 5/8 of it)
  int silhouette_size = 160;
  bool viewer = true;  // also write the WebGL viewer
  ViewerOptions viewer_options;
};

struct ReportSummary {
  int images = 0;  // PNG files written
  int cars = 0, clusters = 0;
  int cars_without_cad = 0;  // silhouettes left out: the CAD file named in the manifest is gone
  int car_files = 0;         // the viewer's per-car data files
  std::vector<std::string> problems;  // bundle_problems: stated on the page; the caller prints them too
};

// Reads BUNDLE/manifest.json (which must say "complete": true) and the bundle's meshes, and writes the report
// into `out`. Throws shape::Error naming the file when the manifest is missing, unreadable or incomplete, a
// bundle file fails to load (read_mesh, read_npy, or a basis of the wrong shape), the bundle is inconsistent
// (ShapeBasis::load, bundle_problems), the viewer cannot be written (write_viewer), or a file cannot be
// written. A car whose converted mesh or CAD file is missing is drawn around and listed in `problems`.
ReportSummary write_report(const std::filesystem::path& bundle, const std::filesystem::path& out,
                           const ReportOptions& options = {});

}  // namespace shape
