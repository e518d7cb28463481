#include <malloc.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <vector>

#include "apps/shapekit/command.h"
#include "libshape/core/error.h"
#include "libshape/core/version.h"

namespace shapekit {
namespace {

struct Entry {
  std::string name, description;
  Setup setup;
};

// Function-local static: commands register from static initializers in other translation units.
std::vector<Entry>& registry() {
  static std::vector<Entry> entries;
  return entries;
}

}  // namespace

Command::Command(std::string name, std::string description, Setup setup) {
  registry().push_back({std::move(name), std::move(description), std::move(setup)});
}

}  // namespace shapekit

int main(int argc, char** argv) {
  // Conversion allocates per-view images of up to half a megabyte, anew at every stage of every car. glibc
  // serves blocks that size by mmap and unmaps them on free, so each one is paged in again, zero-filled by
  // the kernel; kept in the heap instead, they are reused from car to car (docs/conversion.md measures the
  // system time this saves). Free memory goes back to the system only once a gigabyte of it gathers at the
  // heap's top.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  CLI::App app{
      "shapekit: turn vehicle CAD models into a compact, learnable 3D shape space (libshape " SHAPEKIT_VERSION
      ")"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("shapekit ") + SHAPEKIT_VERSION);
  auto& entries = shapekit::registry();
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  std::map<CLI::App*, std::pair<std::string, shapekit::Action>> actions;
  for (auto& e : entries) {
    CLI::App* sub = app.add_subcommand(e.name, e.description);
    actions[sub] = {e.name, e.setup(*sub)};
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  for (auto& [sub, named] : actions) {
    if (!sub->parsed()) continue;
    try {
      return named.second();
    } catch (const std::exception& e) {
      std::cerr << "shapekit " << named.first << ": error: " << e.what() << std::endl;
      return 1;
    }
  }
  return 1;
}
