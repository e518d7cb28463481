#pragma once
// Subcommand registry of the shapekit CLI. Each cmd_*.cpp defines one static `Command` object whose setup
// function declares the subcommand's options on `app` and returns the action to run after parsing:
//
//   static shapekit::Command cmd("info", "Summarize meshes", [](CLI::App& app) {
//     auto opts = std::make_shared<Options>();
//     app.add_option("files", opts->files)->required();
//     return [opts] { ...call the library...; return 0; };
//   });
//
// The action returns the process exit status. It may throw shape::Error (or any std::exception): main()
// prints "shapekit <name>: error: <message>" and exits with status 1.
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace shapekit {

using Action = std::function<int()>;
using Setup = std::function<Action(CLI::App&)>;

struct Command {
  Command(std::string name, std::string description, Setup setup);
};

}  // namespace shapekit
