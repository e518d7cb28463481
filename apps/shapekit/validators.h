#pragma once
// Option checks shared by the subcommands, so that every bad value is refused at parse time with the
// option's range ("--iters: value -5 not in [1, 10000000]"), before any work. CLI::Range alone lets NaN
// through (every comparison with NaN is false); these refuse it.
#include <cmath>
#include <sstream>
#include <string>

#include <CLI/CLI.hpp>

namespace shapekit {

// A finite number in [lo, hi], or in (lo, hi] when lo_open (e.g. a positive scale).
inline CLI::Validator finite_range(double lo, double hi, bool lo_open = false) {
  std::ostringstream range;
  range << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
  const std::string name = range.str();
  return CLI::Validator(
      [lo, hi, lo_open, name](std::string& text) -> std::string {
        double v = 0;
        std::istringstream in(text);
        in >> v;
        if (in.fail() || !in.eof() || !std::isfinite(v) || v < lo || v > hi || (lo_open && v == lo))
          return "value " + text + " not in " + name;
        return "";
      },
      "in " + name);
}

// An integer in [lo, hi].
inline CLI::Validator int_range(long long lo, long long hi) {
  const std::string name = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, name](std::string& text) -> std::string {
        long long v = 0;
        std::istringstream in(text);
        in >> v;
        if (in.fail() || !in.eof() || v < lo || v > hi) return "value " + text + " not in " + name;
        return "";
      },
      "in " + name);
}

}  // namespace shapekit
