// shapekit synth --out DIR [--seed N] [--cars N] [--instances N]: the embedded default input, a procedural
// CAD set with keypoint annotations in ApolloCar3D's layout (libshape/synth/synth_dataset.h).
// shapekit synth --thin-parts --out DIR: the thin-part test shapes (libshape/synth/thin_part_shapes.h) as
// DIR/<name>.obj instead.
#include <filesystem>
#include <iostream>
#include <memory>

#include "apps/shapekit/command.h"
#include "apps/shapekit/validators.h"
#include "libshape/io/write_mesh.h"
#include "libshape/synth/synth_dataset.h"
#include "libshape/synth/thin_part_shapes.h"

namespace {

struct Options {
  std::string out;
  shape::SynthOptions synth;
  bool thin_parts = false;
};

shapekit::Command cmd("synth",
                      "Write a small procedural CAD set with keypoint annotations (ApolloCar3D layout)",
                      [](CLI::App& app) {
                        auto o = std::make_shared<Options>();
                        app.add_option("--out", o->out, "output folder")->required();
                        app.add_option("--seed", o->synth.seed, "random seed")
                            ->capture_default_str()
                            ->check(shapekit::int_range(0, 9223372036854775807LL));
                        app.add_option("--cars", o->synth.cars, "number of cars")
                            ->capture_default_str()
                            ->check(shapekit::int_range(1, 100000));
                        app.add_option("--instances", o->synth.instances_per_car, "annotated views per car")
                            ->capture_default_str()
                            ->check(shapekit::int_range(1, 100000));
                        app.add_option("--noise", o->synth.keypoint_noise_px, "keypoint noise sigma, pixels")
                            ->capture_default_str()
                            ->check(shapekit::finite_range(0, 1000));
                        app.add_flag("--thin-parts", o->thin_parts,
                                     "write the thin-part test shapes (aircraft, motorbike, spoiler car) as "
                                     "OUT/<name>.obj instead");
                        return [o] {
                          if (o->thin_parts) {
                            std::filesystem::create_directories(o->out);
                            for (const auto& s : shape::make_thin_part_shapes())
                              shape::write_obj(std::filesystem::path(o->out) / (s.name + ".obj"), s.V, s.F);
                            std::cout << "wrote 3 thin-part shapes to " << o->out << std::endl;
                            return 0;
                          }
                          const shape::SynthSummary s = shape::write_synth_dataset(o->out, o->synth);
                          std::cout << "wrote " << s.cars << " cars (" << s.vertices << " vertices, "
                                    << s.faces << " faces), " << s.annotations << " annotations in "
                                    << s.images << " images (" << s.labelled_keypoints
                                    << " labelled keypoints) to " << o->out << std::endl;
                          return 0;
                        };
                      });

}  // namespace
