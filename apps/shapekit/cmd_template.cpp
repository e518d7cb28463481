// shapekit template --out FILE: writes the default 1352-vertex conversion template (or another resolution).
#include <cstdio>
#include <iostream>
#include <memory>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/core/error.h"
#include "libshape/io/write_mesh.h"
#include "libshape/template/spherified_cube.h"

namespace {

struct Options {
  std::string out;
  int n = 15;
  std::string map = "spherified";
};

shapekit::Command cmd("template",
                      "Write the spherified-cube conversion template (default 1352 vertices / 2700 faces)",
                      [](CLI::App& app) {
                        auto o = std::make_shared<Options>();
                        app.add_option("--out", o->out, "output mesh (.obj or .ply)")->required();
                        app.add_option("--n", o->n, "quads per cube-face side (15 gives 1352 vertices)")
                            ->check(shapekit::int_range(1, 200));
                        app.add_option("--map", o->map, "cube-to-sphere map")
                            ->check(CLI::IsMember({"equal-angle", "spherified", "normalize"}));
                        return [o] {
                          const shape::CubeToSphere map =
                              o->map == "normalize"    ? shape::CubeToSphere::Normalize
                              : o->map == "spherified" ? shape::CubeToSphere::Spherified
                                                       : shape::CubeToSphere::EqualAngle;
                          Eigen::MatrixXd V;
                          Eigen::MatrixXi F;
                          shape::make_spherified_cube(o->n, V, F, map);
                          shape::write_mesh(o->out, V, F);
                          const auto q = shape::triangle_quality(V, F);
                          std::printf(
                              "wrote %s: %ld vertices, %ld faces; edge min/max %.3f, angles %.1f..%.1f deg\n",
                              o->out.c_str(), static_cast<long>(V.rows()), static_cast<long>(F.rows()),
                              q.min_over_max_edge, q.min_angle_deg, q.max_angle_deg);
                          return 0;
                        };
                      });

}  // namespace
