// Every CLI option is checked at parse time or before any work, and a bad value is refused with the
// option's range (issue #18 §1.6, §1.7). Nothing here converts a car: each case fails before the first.
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "test_support.h"

namespace {

void expect_refused(const std::string& args, const std::string& message) {
  const auto r = shape::test::run_cli(args);
  EXPECT_NE(r.status, 0) << args;
  EXPECT_NE(r.output.find(message), std::string::npos) << args << "\n" << r.output;
}

TEST(CliOptions, OutOfRangeValuesAreRefusedWithTheRange) {
  shape::test::TempDir dir("cli-options");
  const std::string d = "deform --cad '" + dir.path().string() + "' --out '" + (dir / "out").string() + "'";
  expect_refused(d + " --iters -5", "--iters: value -5 not in [1, 10000000]");
  expect_refused(d + " --iters 0", "--iters: value 0 not in [1, 10000000]");
  expect_refused(d + " --surface-weight nan", "--surface-weight: value nan not in [0, 1e+06]");
  expect_refused(d + " --surface-weight -1", "--surface-weight: value -1 not in [0, 1e+06]");
  expect_refused(d + " --views 0", "--views: value 0 not in [1, 100000]");
  expect_refused(d + " --res 5000", "--res: value 5000 not in [4, 4096]");
  expect_refused(d + " --views-per-iter -2", "--views-per-iter: value -2 not in [0, 100000]");
  expect_refused(d + " --seed -1", "--seed: value -1 not in");
  EXPECT_FALSE(std::filesystem::exists(dir / "out"));

  const std::string p = "pca --meshes m --clusters c.json --out '" + (dir / "p").string() + "'";
  for (const char* bad : {"-1", "0", "nan", "inf"})
    expect_refused(p + " --input-scale " + bad,
                   std::string("--input-scale: value ") + bad + " not in (0, 1e+06]");
  expect_refused(p + " --explained-variance 1.5", "--explained-variance: value 1.5 not in (0, 1]");
  expect_refused(p + " --max-components 0", "--max-components: value 0 not in [1, 100000]");

  const std::string c = "cluster --meshes m --out '" + (dir / "c").string() + "'";
  expect_refused(c + " --k 0", "--k: value 0 not in [1, 100000]");
  expect_refused(c + " --input-scale nan", "--input-scale: value nan not in (0, 1e+06]");
  expect_refused(c + " --normalize sideways", "--normalize: sideways not in");

  const std::string e = "eval --cad a --meshes b";
  expect_refused(e + " --scale 0", "--scale: value 0 not in (0, 1e+06]");
  expect_refused(e + " --res 0", "--res: value 0 not in [1, 8192]");
  expect_refused(e + " --threads -1", "--threads: value -1 not in [0, 256]");
  expect_refused(e + " --view-pictures p --view-picture-count 0",
                 "--view-picture-count: value 0 not in [1, 100000]");

  const std::string l = "landmarks --meshes m --annotations a --models m.csv --intrinsics k --out o";
  expect_refused(l + " --top 0", "--top: value 0 not in [1, 100000]");
  expect_refused(l + " --depth-tolerance nan", "--depth-tolerance: value nan not in [0, 1e+06]");
  expect_refused(l + " --scale -2", "--scale: value -2 not in (0, 1e+06]");

  expect_refused("synth --out '" + (dir / "s").string() + "' --cars 0", "--cars: value 0 not in [1, 100000]");
  expect_refused("synth --out '" + (dir / "s").string() + "' --noise nan",
                 "--noise: value nan not in [0, 1000]");
  expect_refused("template --out t.obj --n 0", "--n: value 0 not in [1, 200]");
  expect_refused("inspect b --out r --modes -1", "--modes: value -1 not in [0, 100]");
}

// Outputs are checked before the work: `eval --json` into a folder that cannot be written fails before the
// meshes are even looked for (their folders here do not exist).
TEST(CliOptions, UnwritableOutputsFailFirst) {
  const auto r = shape::test::run_cli("eval --cad /nonexistent/a --meshes /nonexistent/b --json /proc/x");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("'/proc/x': cannot write in '/proc'"), std::string::npos) << r.output;
  const auto p =
      shape::test::run_cli("eval --cad /nonexistent/a --meshes /nonexistent/b --view-pictures /proc/x");
  EXPECT_EQ(p.status, 1);
  EXPECT_NE(p.output.find("'/proc/x'"), std::string::npos) << p.output;
  shape::test::TempDir dir("cli-options");
  const auto d = shape::test::run_cli("deform --cad '" + dir.path().string() + "' --out /proc/shapekit-out");
  EXPECT_EQ(d.status, 1);
  EXPECT_NE(d.output.find("'/proc/shapekit-out': cannot create the folder"), std::string::npos) << d.output;
}

}  // namespace
