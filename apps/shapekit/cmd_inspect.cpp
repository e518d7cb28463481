// shapekit inspect BUNDLE --out REPORT: a static HTML report with PNG pictures of a built bundle
// (libshape/report/write_report.h).
#include <iostream>
#include <memory>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/report/write_report.h"

namespace {

struct Options {
  std::string bundle, out;
  shape::ReportOptions report;
};

shapekit::Command cmd(
    "inspect", "Write a static HTML report (PNG pictures, tables) of a bundle from shapekit build",
    [](CLI::App& app) {
      auto o = std::make_shared<Options>();
      app.add_option("bundle", o->bundle, "bundle folder (shapekit build --out)")->required();
      app.add_option("--out", o->out, "report folder (index.html, img/)")->required();
      app.add_option("--modes", o->report.modes, "modes swept per cluster")
          ->capture_default_str()
          ->check(shapekit::int_range(0, 100));
      return [o] {
        const shape::ReportSummary s = shape::write_report(o->bundle, o->out, o->report);
        std::cout << "report written to " << o->out << "/index.html: " << s.clusters << " clusters, "
                  << s.cars << " cars, " << s.images << " pictures";
        if (s.cars_without_cad) std::cout << " (" << s.cars_without_cad << " cars without their CAD file)";
        std::cout << std::endl;
        return 0;
      };
    });

}  // namespace
