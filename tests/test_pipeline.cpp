// shapekit build: step cache, hashing, presets, and the whole pipeline on a tiny synthetic set, including
// kill -9 in the middle of conversion and resuming, and sharded conversion gathered with --from-shards.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <map>
#include <thread>

#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/core/version.h"
#include "libshape/deform/deform_preset.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/read_mesh.h"
#include "libshape/pipeline/build_bundle.h"
#include "libshape/pipeline/records.h"
#include "libshape/pipeline/sha256.h"
#include "libshape/pipeline/step_cache.h"
#include "libshape/synth/synth_dataset.h"
#include "test_support.h"

extern char** environ;

namespace fs = std::filesystem;
using nlohmann::json;
using shape::test::TempDir;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

// A tiny synthetic set and the build options that make it fast: 6 cars, 2 clusters, a few dozen Adam steps
// at 32² over 6 views, the quick evaluation.
struct TinySet {
  TempDir dir{"pipeline"};
  TinySet() {
    shape::SynthOptions o;
    o.cars = 6;
    o.instances_per_car = 8;
    shape::write_synth_dataset(dir / "input", o);
  }
  std::string args(const fs::path& out, int iterations = 20, int clusters = 2,
                   const std::string& schedule = "") const {
    const fs::path in = dir / "input";
    return "build --cad '" + (in / "car_models_json").string() + "' --models '" +
           (in / "car_models.csv").string() + "' --annotations '" + (in / "keypoints_vote.json").string() +
           "' --intrinsics '" + (in / "camera_intrinsic.json").string() + "' --out '" + out.string() +
           "' --schedule " + (schedule.empty() ? "32:4e-4:" + std::to_string(iterations) : schedule) +
           " --views 6 --eval quick --restarts 4 --clusters " + std::to_string(clusters);
  }
};

// JSON-lines log of a --log-json run → (step, name) → cached, for the per-car items.
std::map<std::pair<std::string, std::string>, bool> cached_items(const std::string& log) {
  std::map<std::pair<std::string, std::string>, bool> items;
  std::istringstream lines(log);
  std::string line;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] != '{') continue;
    const json e = json::parse(line);
    if (e["event"] == "item") items[{e["step"], e["name"]}] = e["cached"];
  }
  return items;
}

// Every file of the bundle that looks finished (not a hidden temporary) is complete and readable.
void expect_no_partial_files(const fs::path& bundle) {
  for (const auto& e : fs::recursive_directory_iterator(bundle)) {
    if (!e.is_regular_file() || e.path().filename().string()[0] == '.' || e.path().extension() == ".lock")
      continue;
    if (e.path().extension() == ".json") {
      EXPECT_NO_THROW(read_json(e.path())) << e.path();
    } else if (e.path().extension() == ".obj") {
      Eigen::MatrixXd V;
      Eigen::MatrixXi F;
      EXPECT_NO_THROW(shape::read_mesh(e.path(), V, F)) << e.path();
      EXPECT_EQ(V.rows(), 1352) << e.path();
    }
  }
}

}  // namespace

TEST(Sha256, KnownVectors) {
  EXPECT_EQ(shape::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(shape::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(shape::sha256_hex(std::string(1000, 'a')),
            "41edece42d63e8d9bf515a9ba6932e1c20cbc9f5a5d134645adb5db1b9737ea3");
  TempDir dir("sha");
  shape::write_text_atomically(dir / "f.txt", "abc");
  EXPECT_EQ(shape::sha256_file(dir / "f.txt"), shape::sha256_hex("abc"));
  EXPECT_THROW(shape::sha256_file(dir / "missing"), shape::Error);
}

TEST(StepCache, DoneOnlyWithCurrentKeyAndUnchangedOutputs) {
  TempDir dir("cache");
  const shape::StepCache cache(dir.path());
  const std::string key = shape::step_key({{"a", 1}, {"b", "x"}});
  EXPECT_EQ(key, shape::step_key({{"b", "x"}, {"a", 1}}));  // key order does not matter
  EXPECT_NE(key, shape::step_key({{"a", 2}, {"b", "x"}}));
  EXPECT_FALSE(cache.done("s/one", key));
  shape::write_text_atomically(dir / "out" / "r.txt", "result");
  cache.mark_done("s/one", key, {"out/r.txt"}, {{"figure", 3.5}});
  ASSERT_TRUE(cache.done("s/one", key));
  EXPECT_EQ((*cache.done("s/one", key))["figure"], 3.5);
  EXPECT_FALSE(cache.done("s/one", "another key"));
  shape::write_text_atomically(dir / "out" / "r.txt", "changed");
  EXPECT_FALSE(cache.done("s/one", key));
  fs::remove(dir / "out" / "r.txt");
  EXPECT_FALSE(cache.done("s/one", key));
  // A truncated stamp (what a non-atomic writer could leave) reads as not done.
  std::ofstream(cache.stamp_path("s/one")) << "{\"step\": \"s/one\", \"ke";
  EXPECT_FALSE(cache.done("s/one", key));
  EXPECT_THROW(cache.mark_done("s/two", key, {"out/none.txt"}), shape::Error);
}

TEST(StepCache, ImportsFromAnotherCache) {
  TempDir a("cache"), b("cache");
  const shape::StepCache ca(a.path()), cb(b.path());
  shape::write_text_atomically(a / "m" / "x.obj", "v 0 0 0\n");
  ca.mark_done("convert/x", "k1", {"m/x.obj"});
  EXPECT_FALSE(cb.import_from(ca, "convert/x", "k2"));
  EXPECT_FALSE(fs::exists(b / "m" / "x.obj"));
  EXPECT_TRUE(cb.import_from(ca, "convert/x", "k1"));
  EXPECT_TRUE(cb.done("convert/x", "k1"));
  EXPECT_EQ(slurp(b / "m" / "x.obj"), "v 0 0 0\n");
}

TEST(StepCache, RemovesStaleTemporariesAndLocks) {
  TempDir dir("cache");
  fs::create_directories(dir / "sub");
  std::ofstream(dir / "sub" / ".car.obj.tmp.1234.7") << "half";
  std::ofstream(dir / "sub" / "car.obj") << "whole";
  EXPECT_EQ(shape::remove_stale_temporaries(dir.path()), 1);
  EXPECT_FALSE(fs::exists(dir / "sub" / ".car.obj.tmp.1234.7"));
  EXPECT_TRUE(fs::exists(dir / "sub" / "car.obj"));
  const shape::ExclusiveLock lock(dir / "steps" / "build.lock");
  EXPECT_THROW(shape::ExclusiveLock second(dir / "steps" / "build.lock"), shape::Error);
}

TEST(BuildPresets, ParseSchedules) {
  EXPECT_EQ(shape::deform_preset("default").stages.size(), shape::DeformOptions().stages.size());
  EXPECT_EQ(shape::deform_preset("reference").views, shape::reference_deform_options().views);
  const shape::DeformOptions d = shape::deform_preset("32:4e-4:10,64:1e-4:5");
  ASSERT_EQ(d.stages.size(), 2u);
  EXPECT_EQ(d.stages[1].resolution, 64);
  EXPECT_DOUBLE_EQ(d.stages[1].sigma, 1e-4);
  EXPECT_EQ(d.stages[1].iterations, 5);
  // A stage list is the whole schedule: none of the thin path's extras, which the default has.
  EXPECT_TRUE(d.thin_stages.empty());
  EXPECT_EQ(d.thin_restarts, 0);
  EXPECT_EQ(d.thin_polish_steps, 0);
  EXPECT_GT(shape::deform_preset("default").thin_restarts, 0);
  EXPECT_GT(shape::deform_preset("default").thin_polish_steps, 0);
  for (const char* bad : {"", "fast", "32:4e-4", "32:4e-4:10,", "32:-1:10", "32:4e-4:10x"})
    EXPECT_THROW(shape::deform_preset(bad), shape::Error) << bad;
  EXPECT_EQ(shape::eval_preset("quick").views, 24);
  EXPECT_THROW(shape::eval_preset("slow"), shape::Error);
}

TEST(Build, WholePipelineThenRerunSkipsEverything) {
  TinySet set;
  const fs::path out = set.dir / "bundle";
  const auto first = shape::test::run_cli(set.args(out) + " --log-json");
  ASSERT_EQ(first.status, 0) << first.output;
  const json m = read_json(out / "manifest.json");
  EXPECT_TRUE(m["complete"]);
  EXPECT_EQ(m["version"], SHAPEKIT_VERSION);
  EXPECT_EQ(m["template"]["vertices"], 1352);
  EXPECT_EQ(m["inputs"]["annotations"]["sha256"],
            shape::sha256_file(set.dir / "input" / "keypoints_vote.json"));
  EXPECT_EQ(m["params"]["deform"]["views"], 6);
  EXPECT_EQ(m["params"]["cluster"]["k"], 2);
  ASSERT_EQ(m["cars"].size(), 6u);
  for (const auto& car : m["cars"]) {
    EXPECT_EQ(car["cad_sha256"], shape::sha256_file(car["cad"].get<std::string>()));
    EXPECT_GT(car["evaluation"]["iou"].get<double>(), 0.6) << car["name"];
    EXPECT_GT(car["evaluation"]["chamfer"].get<double>(), 0);
    EXPECT_TRUE(car["cluster"].is_number_integer());
    EXPECT_TRUE(car["loo"].contains("divide_conquer_mm"));
  }
  ASSERT_EQ(m["clusters"].size(), 2u);
  EXPECT_EQ(m["clusters"][0]["size"].get<int>() + m["clusters"][1]["size"].get<int>(), 6);
  EXPECT_EQ(m["landmarks"]["keypoints"].size(), 66u);
  EXPECT_GT(m["landmarks"]["error"]["in_sample"]["count"].get<long>(), 0);
  for (const char* t : {"convert_s", "evaluate_s", "cluster_s", "pca_s", "landmarks_s", "total_s"})
    EXPECT_TRUE(m["timings"].contains(t)) << t;
  for (const auto& [rel, hash] : m["files"].items()) EXPECT_EQ(shape::sha256_file(out / rel), hash) << rel;
  for (const char* f : {"clusters.json", "basis.json", "landmarks.json", "kpts_mapping/kpts_mapping.npy",
                        "kpts_mapping/surface_points.json", "merge_mean_car_shape/merge_mean_car_model_0.obj",
                        "pca_components/new_merge_1_components.npy"})
    EXPECT_TRUE(m["files"].contains(f)) << f;
  EXPECT_NE(first.output.find("\"eta_seconds\""), std::string::npos);
  // The manifest reads back as its typed record, and each car's conversion record is the one `deform`
  // writes beside its mesh: same form, same figures, and the same mesh bytes from the same options.
  const shape::Manifest typed = shape::read_manifest(out);
  EXPECT_EQ(json(typed).dump(), m.dump());
  const fs::path one = set.dir / "one";
  const fs::path cad = set.dir / "input" / "car_models_json" / "synth-pickup-03.json";
  const auto d = shape::test::run_cli("deform --cad '" + cad.string() + "' --out '" + one.string() +
                                      "' --schedule 32:4e-4:20 --views 6 --threads 1");
  ASSERT_EQ(d.status, 0) << d.output;
  EXPECT_EQ(slurp(one / "synth-pickup-03.obj"), slurp(out / "converted" / "synth-pickup-03.obj"));
  json sidecar = json(read_json(one / "synth-pickup-03.json").get<shape::ConversionRecord>());
  json in_manifest;
  for (const auto& car : m["cars"])
    if (car["name"] == "synth-pickup-03") in_manifest = car["conversion"];
  ASSERT_TRUE(in_manifest.is_object());
  for (json* j : {&sidecar, &in_manifest}) {
    for (const char* k : {"input", "output", "seconds", "cpu_seconds"}) j->erase(k);
    (*j)["preparation"].erase("cpu_seconds");
  }
  EXPECT_EQ(sidecar.dump(), in_manifest.dump());

  const std::string manifest_files = m["files"].dump();
  const auto again = shape::test::run_cli(set.args(out) + " --log-json");
  ASSERT_EQ(again.status, 0) << again.output;
  const auto items = cached_items(again.output);
  ASSERT_EQ(items.size(), 12u);  // 6 conversions, 6 evaluations
  for (const auto& [item, cached] : items) EXPECT_TRUE(cached) << item.first << " " << item.second;
  EXPECT_NE(again.output.find("landmarks done before, skipped"), std::string::npos);
  const json m2 = read_json(out / "manifest.json");
  EXPECT_EQ(m2["run"]["reused"], 6);
  EXPECT_EQ(m2["files"].dump(), manifest_files);

  // A changed parameter invalidates only what depends on it: the clustering and after, not the conversions.
  const auto k3 = shape::test::run_cli(set.args(out, 20, 3) + " --log-json");
  ASSERT_EQ(k3.status, 0) << k3.output;
  for (const auto& [item, cached] : cached_items(k3.output)) EXPECT_TRUE(cached) << item.second;
  EXPECT_EQ(read_json(out / "manifest.json")["clusters"].size(), 3u);
  EXPECT_TRUE(fs::exists(out / "pca_components" / "new_merge_2_components.npy"));
  // Back to two clusters: the third cluster's files go, they would otherwise join the bundle.
  ASSERT_EQ(shape::test::run_cli(set.args(out) + " --quiet").status, 0);
  EXPECT_FALSE(fs::exists(out / "pca_components" / "new_merge_2_components.npy"));
  EXPECT_FALSE(fs::exists(out / "merge_mean_car_shape" / "merge_mean_car_model_2.obj"));
  EXPECT_EQ(read_json(out / "manifest.json")["files"].dump(), manifest_files);
}

TEST(Build, KillNineDuringConversionThenResume) {
  TinySet set;
  const fs::path out = set.dir / "bundle";
  const fs::path log = set.dir / "killed.log";
  // Long enough per car that the kill lands inside a conversion.
  const std::string cmd =
      "exec '" + shape::test::cli() + "' " + set.args(out, 120) + " --log-json 2>'" + log.string() + "'";
  pid_t pid = 0;
  const char* argv[] = {"/bin/sh", "-c", cmd.c_str(), nullptr};
  ASSERT_EQ(posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ), 0);
  const fs::path stamps = out / "steps" / "convert";
  auto finished = [&] {
    int n = 0;
    std::error_code ec;
    for (auto it = fs::directory_iterator(stamps, ec); !ec && it != fs::directory_iterator();
         it.increment(ec))
      n += it->path().extension() == ".json";
    return n;
  };
  const auto t0 = std::chrono::steady_clock::now();
  while (finished() < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(300))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // into the next car's optimisation
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status))
      << "the build finished before it could be killed; make the schedule longer";
  const int done_before = finished();
  ASSERT_GE(done_before, 2);
  ASSERT_LT(done_before, 6);
  EXPECT_FALSE(fs::exists(out / "manifest.json"));
  expect_no_partial_files(out);

  // What the killed run finished, by stamp content (a redone car would get a fresh stamp and mesh).
  std::map<std::string, std::string> stamps_before;
  for (const auto& e : fs::directory_iterator(stamps))
    stamps_before[e.path().stem().string()] = slurp(e.path());

  const auto resumed = shape::test::run_cli(set.args(out, 120) + " --log-json");
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  const auto items = cached_items(resumed.output);
  int reused = 0;
  for (const auto& [name, stamp] : stamps_before) {
    EXPECT_TRUE(items.at({"convert", name})) << name << " was converted again";
    EXPECT_EQ(slurp(stamps / (name + ".json")), stamp) << name;
    ++reused;
  }
  int recomputed = 0;
  for (const auto& [item, cached] : items)
    if (item.first == "convert" && !cached) ++recomputed;
  EXPECT_EQ(reused + recomputed, 6);
  const json m = read_json(out / "manifest.json");
  EXPECT_TRUE(m["complete"]);
  EXPECT_EQ(m["run"]["reused"], reused);
  EXPECT_EQ(m["run"]["computed"], recomputed);
  expect_no_partial_files(out);
  for (const auto& e : fs::recursive_directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
}

TEST(Build, ShardsThenGather) {
  TinySet set;
  for (int i = 0; i < 2; ++i) {
    const fs::path shard = set.dir / ("shard" + std::to_string(i));
    const auto r = shape::test::run_cli(set.args(shard) + " --quiet --shard " + std::to_string(i) + "/2");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(r.output, "");  // --quiet
    const json m = read_json(shard / "manifest.json");
    EXPECT_FALSE(m["complete"]);
    EXPECT_EQ(m["cars"].size(), 3u);
    EXPECT_EQ(m["shard"]["index"], i);
  }
  const fs::path out = set.dir / "bundle";
  const auto r = shape::test::run_cli(set.args(out) + " --from-shards '" + (set.dir / "shard0").string() +
                                      "' '" + (set.dir / "shard1").string() + "'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("0 converted, 0 done before, 6 from shards"), std::string::npos) << r.output;
  const json m = read_json(out / "manifest.json");
  EXPECT_TRUE(m["complete"]);
  EXPECT_EQ(m["run"]["imported"], 6);
  // Conversion is deterministic, so a car converted in a shard is the car a single run converts.
  EXPECT_EQ(slurp(out / "converted" / "synth-pickup-03.obj"),
            slurp(set.dir / "shard1" / "converted" / "synth-pickup-03.obj"));
}

// What workflow/Snakefile builds on: a shard whose job was killed is recorded by --mark-failed; a gathering
// build with --import-only computes nothing itself and records the cars no shard finished as failed, with
// their shard's reason; --until stops after a whole-set step without writing the manifest.
TEST(Build, ImportOnlyGatherMarkFailedAndUntil) {
  TinySet set;
  const fs::path shard0 = set.dir / "shard0", shard1 = set.dir / "shard1", out = set.dir / "bundle";
  auto r = shape::test::run_cli(set.args(shard0) + " --quiet --shard 0/2");
  ASSERT_EQ(r.status, 0) << r.output;
  r = shape::test::run_cli(set.args(shard1) + " --quiet --shard 1/2 --mark-failed 'job killed: timeout'");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(fs::exists(shard1 / "steps" / "convert"));  // nothing computed
  const json m1 = read_json(shard1 / "manifest.json");
  ASSERT_EQ(m1["cars"].size(), 3u);
  for (const auto& car : m1["cars"]) EXPECT_EQ(car["status"], "failed");

  const std::string gather =
      set.args(out) + " --import-only --from-shards '" + shard0.string() + "' '" + shard1.string() + "'";
  r = shape::test::run_cli(gather);
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("3 car(s) failed"), std::string::npos) << r.output;
  json m = read_json(out / "manifest.json");
  EXPECT_FALSE(m["complete"]);
  EXPECT_EQ(m["run"]["computed"], 0);
  EXPECT_EQ(m["run"]["imported"], 3);
  for (const auto& car : m["cars"]) {
    if (car["status"] == "converted") continue;
    const std::string error = car["error"];
    EXPECT_NE(error.find("shard '" + shard1.string() + "': job killed: timeout"), std::string::npos) << error;
  }

  fs::remove(out / "manifest.json");
  r = shape::test::run_cli(gather + " --allow-failures --until cluster");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "clusters.json"));
  EXPECT_FALSE(fs::exists(out / "basis.json"));
  EXPECT_FALSE(fs::exists(out / "manifest.json"));
  r = shape::test::run_cli(gather + " --allow-failures --until pca");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(out / "basis.json"));
  EXPECT_FALSE(fs::exists(out / "kpts_mapping"));
  r = shape::test::run_cli(gather + " --allow-failures");
  ASSERT_EQ(r.status, 0) << r.output;
  m = read_json(out / "manifest.json");
  EXPECT_TRUE(m["complete"]);
  EXPECT_EQ(m["run"]["failed"], 3);
  EXPECT_EQ(m["run"]["computed"], 0);

  const std::pair<std::string, const char*> refused[] = {
      {set.args(out) + " --import-only", "--import-only needs --from-shards"},
      {set.args(out) + " --mark-failed x", "--mark-failed needs --shard"},
      {set.args(out) + " --shard 0/2 --until pca", "--until and --shard cannot be combined"},
      {set.args(out) + " --until landmarks", "--until: landmarks not in {cluster,pca}"},
  };
  for (const auto& [args, message] : refused) {
    r = shape::test::run_cli(args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << ": " << r.output;
  }
}

// A car whose conversion fails is recorded as failed with its error; the build stops naming it unless
// --allow-failures, which builds the bundle from the other cars.
TEST(Build, FailedCarIsRecordedAndAllowFailuresBuildsTheRest) {
  TinySet set;
  const fs::path out = set.dir / "bundle";
  std::ofstream(set.dir / "input" / "car_models_json" / "synth-suv-02.json")
      << R"({"vertices": [[0, 0, 0]]})";
  auto r = shape::test::run_cli(set.args(out));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("1 car(s) failed, first car 'synth-suv-02'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--allow-failures"), std::string::npos) << r.output;
  json m = read_json(out / "manifest.json");
  EXPECT_FALSE(m["complete"]);
  EXPECT_EQ(m["run"]["failed"], 1);
  for (const auto& car : m["cars"]) {
    const bool bad = car["name"] == "synth-suv-02";
    EXPECT_EQ(car["status"], bad ? "failed" : "converted") << car["name"];
    if (bad) EXPECT_NE(car["error"].get<std::string>().find("conversion failed: "), std::string::npos);
  }

  r = shape::test::run_cli(set.args(out) + " --allow-failures");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("5 done before"), std::string::npos) << r.output;  // the others were kept
  EXPECT_NE(r.output.find("1 failed"), std::string::npos) << r.output;
  m = read_json(out / "manifest.json");
  EXPECT_TRUE(m["complete"]);
  EXPECT_EQ(m["run"]["failed"], 1);
  EXPECT_EQ(m["clusters"][0]["size"].get<int>() + m["clusters"][1]["size"].get<int>(), 5);
  EXPECT_FALSE(fs::exists(out / "converted" / "synth-suv-02.obj"));
  EXPECT_FALSE(m["files"].contains("converted/synth-suv-02.obj"));
  EXPECT_TRUE(m["runtime"]["loadable"]);
}

// Every option is checked before the first car: a bad value is refused with its range, a bad split or an
// unwritable output before any conversion starts (no step is stamped).
TEST(Build, OptionsCheckedBeforeAnyWork) {
  TinySet set;
  const fs::path out = set.dir / "bundle";
  const std::pair<const char*, const char*> cases[] = {
      {" --views -1", "--views: value -1 not in [0, 100000]"},
      {" --split c", "--split: c not in {all,a,b}"},
      {" --threads 0", "--threads: value 0 not in [1, 256]"},
      {" --explained-variance nan", "--explained-variance: value nan not in (0, 1]"},
      {" --max-components 0", "--max-components: value 0 not in [1, 100000]"},
      {" --normalization sideways", "--normalization: sideways not in"},
  };
  for (const auto& [extra, message] : cases) {
    const auto r = shape::test::run_cli(set.args(out) + extra);
    EXPECT_NE(r.status, 0) << extra;
    EXPECT_NE(r.output.find(message), std::string::npos) << extra << ": " << r.output;
    EXPECT_FALSE(fs::exists(out / "steps" / "convert")) << extra << " started converting";
  }
  const auto k7 = shape::test::run_cli(set.args(out, 20, 7));
  EXPECT_NE(k7.output.find("--clusters 7: more clusters than the 6 cars"), std::string::npos) << k7.output;
  EXPECT_FALSE(fs::exists(out / "steps" / "convert"));
  const auto r = shape::test::run_cli(set.args("/proc/shapekit-bundle"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("'/proc/shapekit-bundle': cannot create the folder"), std::string::npos)
      << r.output;
}

TEST(Build, BadInput) {
  TinySet set;
  const fs::path out = set.dir / "bundle";
  auto r = shape::test::run_cli(set.args(out) + " --shard 2/2");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("expected 0 <= i < n"), std::string::npos) << r.output;
  r = shape::test::run_cli(set.args(out) + " --shard x");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--shard 'x'"), std::string::npos) << r.output;
  r = shape::test::run_cli(set.args(out, 20, 2, "fast"));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("schedule 'fast'"), std::string::npos) << r.output;
  fs::remove(set.dir / "input" / "car_models_json" / "synth-hatchback-05.json");
  r = shape::test::run_cli(set.args(out));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("no CAD file for model 5 'synth-hatchback-05'"), std::string::npos) << r.output;
}
