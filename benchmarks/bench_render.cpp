// Soft rasterizer cost: forward + backward of the 2700-face default template, one view, the inner loop of
// every deformation step. The template is stretched to a car's proportions in the unit box and seen from a
// generic view. soft_forward_backward: 64×64 at σ = 1e-4 (SoftRas's demo_deform setting), σ scaled with
// the pixel area at the other sizes; default_schedule_stage: each stage (resolution, σ) of the default
// conversion schedule, DeformOptions().stages. The second argument picks the forward pass: 0 the SIMD path
// (the default, the best instruction set of this CPU), 1 the scalar reference. Counters: the surviving
// (pixel, face) pairs and the CPU time per pair of the whole forward + loss + backward. The environment
// variable SHAPEKIT_SIMD_TARGET (e.g. AVX2) restricts the SIMD path to one instruction set: valgrind's
// callgrind, which gives load-independent instruction counts, does not run AVX-512.
// hard_silhouette / hard_face_buffer: the exact rasterizer on a procedural CAD-like car (a triangle soup of
// about 3000 faces, interior parts included) from a generic view at each default stage's resolution: the
// target silhouettes conversion fits (deform/deform_objective.h, projection included) and the face-id and
// depth buffer of the outer-surface and evaluation renders. Counter: the CPU time per CAD face.
#include <cstdlib>
#include <random>

#include <benchmark/benchmark.h>

#include "libshape/deform/deform_objective.h"
#include "libshape/deform/deform_to_template.h"
#include "libshape/render/camera.h"
#include "libshape/render/neg_iou_loss.h"
#include "libshape/render/rasterize_faces.h"
#include "libshape/render/soft_rasterize.h"
#include "libshape/synth/procedural_car.h"
#include "libshape/template/load_template.h"

namespace {

const bool simd_restricted = [] {
  const char* target = std::getenv("SHAPEKIT_SIMD_TARGET");
  if (target) shape::restrict_soft_raster_simd_target(target);
  return target != nullptr;
}();

void run_forward_backward(benchmark::State& state, int res, double sigma) {
  const shape::SoftRasterPath path =
      state.range(1) ? shape::SoftRasterPath::Scalar : shape::SoftRasterPath::Simd;
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::load_template("", V, F);
  V.col(0) *= 0.2;
  V.col(1) *= 0.15;
  V.col(2) *= 0.5;
  const auto cam = shape::look_at_camera(2.732, 30, 45, 15.0);
  const shape::SoftRasterSettings s{res, res, sigma, 1e-4, path};
  const std::vector<double> target(static_cast<size_t>(res) * res, 0.5);
  Eigen::MatrixXd g(V.rows(), 3);
  shape::SoftSilhouette sil;
  std::vector<double> dA;
  for (auto _ : state) {
    shape::soft_rasterize(V, F, cam, s, sil);
    benchmark::DoNotOptimize(shape::neg_iou_loss(sil.alpha, target, &dA));
    g.setZero();
    shape::accumulate_soft_rasterize_backward(V, cam, sil, dA, g);
    benchmark::DoNotOptimize(g.data());
  }
  const double pairs = static_cast<double>(sil.pairs.count);
  state.counters["pairs"] = pairs;
  state.counters["per_pair"] =
      benchmark::Counter(pairs, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(std::string(state.range(1) ? "scalar" : "SIMD " + shape::soft_raster_simd_targets().at(0)) +
                 ", " + std::to_string(res) + "px sigma " + std::to_string(sigma));
}

void soft_forward_backward(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  run_forward_backward(state, res, 1e-4 * (64.0 / res) * (64.0 / res));
}
BENCHMARK(soft_forward_backward)->ArgsProduct({{64, 32, 128}, {0, 1}})->Unit(benchmark::kMicrosecond);

void default_schedule_stage(benchmark::State& state) {
  const shape::DeformStage stage = shape::DeformOptions().stages.at(static_cast<size_t>(state.range(0)));
  run_forward_backward(state, stage.resolution, stage.sigma);
}
BENCHMARK(default_schedule_stage)->ArgsProduct({{0, 1, 2, 3}, {0, 1}})->Unit(benchmark::kMicrosecond);

// The CAD in the unit box (longest side 1, centred), as conversion sees it.
Eigen::MatrixXd normalized_cad(Eigen::MatrixXi& F) {
  std::mt19937_64 rng(7);
  shape::ProceduralCar car = shape::make_procedural_car(shape::CarBody::Sedan, "bench", rng);
  const Eigen::RowVector3d lo = car.V.colwise().minCoeff(), hi = car.V.colwise().maxCoeff();
  F = car.F;
  return (car.V.rowwise() - 0.5 * (lo + hi)) / (hi - lo).maxCoeff();
}

void count_faces(benchmark::State& state, const Eigen::MatrixXi& F) {
  state.counters["faces"] = static_cast<double>(F.rows());
  state.counters["per_face"] =
      benchmark::Counter(static_cast<double>(F.rows()),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void hard_silhouette(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  Eigen::MatrixXi F;
  const Eigen::MatrixXd V = normalized_cad(F);
  const auto cam = shape::look_at_camera(2.732, 30, 45, 15.0);
  for (auto _ : state) benchmark::DoNotOptimize(shape::hard_silhouette(V, F, cam, res).data());
  count_faces(state, F);
}
BENCHMARK(hard_silhouette)->Arg(32)->Arg(64)->Arg(128)->Arg(256)->Unit(benchmark::kMicrosecond);

void hard_face_buffer(benchmark::State& state) {
  const int res = static_cast<int>(state.range(0));
  Eigen::MatrixXi F;
  const Eigen::MatrixXd P =
      shape::project_to_pixels(normalized_cad(F), shape::look_at_camera(2.732, 30, 45, 15.0), res, res);
  shape::FaceBuffer buf;
  for (auto _ : state) {
    shape::rasterize_faces(P, F, res, res, 1e-6, buf);
    benchmark::DoNotOptimize(buf.face.data());
  }
  count_faces(state, F);
}
BENCHMARK(hard_face_buffer)->Arg(32)->Arg(64)->Arg(128)->Arg(256)->Unit(benchmark::kMicrosecond);

}  // namespace
