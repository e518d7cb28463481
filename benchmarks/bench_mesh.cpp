// Nearest-point queries (mesh/closest_point_tree.h), the conversion's 3D term and the evaluation's surface
// distances: the outer surface of a procedural CAD-like car (about 3000 faces, the size of an ApolloCar3D
// model) in the unit box, queried from the 1352 vertices of the default template stretched over it, as
// conversion does at every step. closest_point_tree_hinted: each query starts from its previous answer
// (the conversion's case: vertices move little between steps); closest_point_tree_cold: no hint (the
// evaluation's). Counter: CPU time per query.
#include <random>

#include <benchmark/benchmark.h>

#include "libshape/mesh/closest_point_tree.h"
#include "libshape/synth/procedural_car.h"
#include "libshape/template/load_template.h"

namespace {

struct Queries {
  Eigen::MatrixXd V;  // the car, unit box
  Eigen::MatrixXi F;
  Eigen::MatrixXd Q;  // the template's vertices over it
};

Queries make_queries() {
  std::mt19937_64 rng(7);
  const shape::ProceduralCar car = shape::make_procedural_car(shape::CarBody::Sedan, "bench", rng);
  const Eigen::RowVector3d lo = car.V.colwise().minCoeff(), hi = car.V.colwise().maxCoeff();
  Queries q;
  q.V = (car.V.rowwise() - 0.5 * (lo + hi)) / (hi - lo).maxCoeff();
  q.F = car.F;
  Eigen::MatrixXi TF;
  shape::load_template("", q.Q, TF);
  const Eigen::RowVector3d extent = (hi - lo) / (hi - lo).maxCoeff();
  q.Q = q.Q.array().rowwise() * (1.05 * extent.array());  // the template (unit box) over the car's box
  return q;
}

void count_queries(benchmark::State& state, const Queries& q) {
  state.counters["per_query"] =
      benchmark::Counter(static_cast<double>(q.Q.rows()),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void closest_point_tree_hinted(benchmark::State& state) {
  const Queries q = make_queries();
  const shape::ClosestPointTree tree(q.V, q.F);
  Eigen::MatrixXd hint(q.Q.rows(), 3);
  for (Eigen::Index i = 0; i < q.Q.rows(); ++i) hint.row(i) = tree.closest_point(q.Q.row(i).transpose());
  for (auto _ : state)
    for (Eigen::Index i = 0; i < q.Q.rows(); ++i)
      hint.row(i) = tree.closest_point(q.Q.row(i).transpose(), hint.row(i).transpose()).transpose();
  benchmark::DoNotOptimize(hint.data());
  count_queries(state, q);
}
BENCHMARK(closest_point_tree_hinted)->Unit(benchmark::kMicrosecond);

void closest_point_tree_cold(benchmark::State& state) {
  const Queries q = make_queries();
  const shape::ClosestPointTree tree(q.V, q.F);
  double sum = 0;
  for (auto _ : state)
    for (Eigen::Index i = 0; i < q.Q.rows(); ++i) sum += tree.closest_point(q.Q.row(i).transpose()).x();
  benchmark::DoNotOptimize(sum);
  count_queries(state, q);
}
BENCHMARK(closest_point_tree_cold)->Unit(benchmark::kMicrosecond);

}  // namespace
