// shapekit inspect BUNDLE --out REPORT: an HTML report of a built bundle, PNG pictures and tables
// (libshape/report/write_report.h) and an interactive WebGL viewer (libshape/report/write_viewer.h).
#include <iostream>
#include <memory>
#include <string>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/report/write_report.h"

namespace {

struct Options {
  std::string bundle, out;
  shape::ReportOptions report;
};

shapekit::Command cmd(
    "inspect", "Write an HTML report (PNG pictures, tables, a WebGL viewer) of a bundle from shapekit build",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("bundle", o->bundle, "bundle folder (shapekit build --out)")->required();
      app.add_option("--out", o->out, "report folder (index.html, img/, viewer.html, viewer/, data/)")->required();
      app.add_option("--modes", o->report.modes, "modes swept per cluster")
          ->capture_default_str()
          ->check(shapekit::int_range(0, 100));
      app.add_flag("!--no-viewer", o->report.viewer, "write only the static pages (no viewer.html)");
      app.add_option("--three-dir", o->report.viewer_options.three_dir,
                     "folder of three.min.js (default: $SHAPEKIT_THREE_DIR, else Debian's libjs-three)");
      app.add_option("--outer-views", o->report.viewer_options.outer_views,
                     "cameras of the CAD outer surface behind the distance colours (0: the evaluation's)")
          ->check(shapekit::int_range(0, 100000));
      app.add_option("--outer-resolution", o->report.viewer_options.outer_resolution,
                     "their resolution in pixels (0: the evaluation's)")
          ->check(shapekit::int_range(0, 16384));
      return [o] {
        const shape::ReportSummary s = shape::write_report(o->bundle, o->out, o->report);
        for (const std::string& p : s.problems) std::cerr << "shapekit inspect: warning: " << p << "\n";
        std::cout << "report written to " << o->out << "/index.html: " << s.clusters << " clusters, "
                  << s.cars << " cars, " << s.images << " pictures";
        if (s.cars_without_cad) std::cout << " (" << s.cars_without_cad << " cars without their CAD file)";
        if (o->report.viewer) std::cout << "; viewer " << o->out << "/viewer.html (" << s.car_files << " cars)";
        std::cout << std::endl;
        return 0;
      };
    });

}  // namespace
