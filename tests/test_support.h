#pragma once
// Helpers shared by the GoogleTest executables: where the shared data and the CLI are, temporary folders,
// running the CLI, and finite differences for gradient checks.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <Eigen/Core>

#include "libshape/template/spherified_cube.h"

namespace shape::test {

// An axis-aligned box as a 12-triangle soup (8 shared corners), half extents h.
inline void box(const Eigen::Vector3d& h, Eigen::MatrixXd& V, Eigen::MatrixXi& F) {
  V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    V.row(i) << (i & 1 ? h.x() : -h.x()), (i & 2 ? h.y() : -h.y()), (i & 4 ? h.z() : -h.z());
  F.resize(12, 3);
  F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3,
      7, 5;
}

// A car-sized closed ellipsoid (half-extents 0.9 × 0.7 × 2.3 m): the spherified cube of resolution n.
inline void car_ellipsoid(Eigen::MatrixXd& V, Eigen::MatrixXi& F, int n = 10) {
  make_spherified_cube(n, V, F);
  V = V * Eigen::Vector3d(0.9, 0.7, 2.3).asDiagonal();
}

inline std::filesystem::path shared_dir() {
  if (const char* env = std::getenv("SHAPEKIT_SHARED_DIR")) return env;
  return SHAPEKIT_SHARED_DIR;
}
inline std::filesystem::path apollo_dir() { return shared_dir() / "data" / "apollocar3d"; }
inline std::filesystem::path gsnet_dir() { return shared_dir() / "reference" / "gsnet-release"; }
inline std::filesystem::path source_dir() { return SHAPEKIT_SOURCE_DIR; }
inline std::string cli() { return SHAPEKIT_CLI; }

// Skips the current test with a clear message where ../shared is absent.
#define SHAPEKIT_REQUIRE_SHARED()                                                 \
  do {                                                                            \
    if (!std::filesystem::exists(::shape::test::apollo_dir() / "car_models.csv")) \
      GTEST_SKIP() << "shared data not found at " << ::shape::test::shared_dir()  \
                   << " (set SHAPEKIT_SHARED_DIR)";                               \
  } while (0)

// A fresh, empty folder under the system temp folder, removed when the object dies.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "shapekit") {
    std::string pattern = (std::filesystem::temp_directory_path() / (tag + "-XXXXXX")).string();
    path_ = ::mkdtemp(pattern.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

struct RunResult {
  int status = -1;
  std::string output;  // stdout and stderr together
};

// Central differences of a scalar function f(X) over every entry of X (n×3 vertices), step h.
template <class F>
Eigen::MatrixXd central_differences(const Eigen::MatrixXd& X, F&& f, double h = 1e-6) {
  Eigen::MatrixXd fd(X.rows(), X.cols());
  for (Eigen::Index i = 0; i < X.rows(); ++i)
    for (Eigen::Index k = 0; k < X.cols(); ++k) {
      Eigen::MatrixXd P = X, M = X;
      P(i, k) += h;
      M(i, k) -= h;
      fd(i, k) = (f(P) - f(M)) / (2 * h);
    }
  return fd;
}

// Runs `shapekit <args>` through the shell and captures its output.
inline RunResult run_cli(const std::string& args) {
  RunResult r;
  const std::string cmd = "'" + cli() + "' " + args + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) r.output.append(buf, n);
  const int raw = ::pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return r;
}

}  // namespace shape::test
