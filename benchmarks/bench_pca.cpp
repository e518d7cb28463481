// The overview's PCA in `shapekit inspect` (report/write_viewer.h) at the scale of issue #16: the first two
// components of 3,500 cars × 4,056 coordinates (1,352 vertices), a random matrix of rank 20 (spreads 1/(k+1))
// plus noise 0.05. BM_TopPca: pca/top_components.h (what the viewer uses); BM_FullPca: fit_pca (a full
// BDCSVD, the viewer's first version; over a minute, so one iteration). docs/inspect.md gives the figures and
// the command.
#include <random>

#include <benchmark/benchmark.h>

#include "libshape/pca/pca.h"
#include "libshape/pca/top_components.h"

namespace {

const Eigen::MatrixXd& cars() {
  static const Eigen::MatrixXd X = [] {
    const int n = 3500, d = 4056, rank = 20;
    std::mt19937 rng(7);
    std::normal_distribution<double> g(0.0, 1.0);
    Eigen::MatrixXd B(rank, d), C(n, rank);
    for (int i = 0; i < rank; ++i)
      for (int j = 0; j < d; ++j) B(i, j) = g(rng);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < rank; ++k) C(i, k) = g(rng) / (k + 1);
    Eigen::MatrixXd M = C * B;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < d; ++j) M(i, j) += 0.05 * g(rng);
    return M;
  }();
  return X;
}

void BM_TopPca(benchmark::State& state) {
  const Eigen::MatrixXd& X = cars();
  int iterations = 0;
  for (auto _ : state) {
    const shape::PcaModel m = shape::fit_pca_top(X, 2, {}, &iterations);
    benchmark::DoNotOptimize(m.variance.data());
  }
  state.counters["subspace_iterations"] = iterations;
}
BENCHMARK(BM_TopPca)->Unit(benchmark::kSecond)->UseRealTime();

void BM_FullPca(benchmark::State& state) {
  const Eigen::MatrixXd& X = cars();
  shape::PcaOptions o;
  o.max_components = 2;
  o.explained_variance = 1.0;
  for (auto _ : state) {
    const shape::PcaModel m = shape::fit_pca(X, o);
    benchmark::DoNotOptimize(m.variance.data());
  }
}
BENCHMARK(BM_FullPca)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
