// Soft rasterizer cost: forward + backward of the 2700-face default template at 64×64, one view, σ = 1e-4
// (SoftRas's demo_deform setting), the inner loop of every deformation step. The template is stretched to
// a car's proportions in the unit box and seen from a generic view.
#include <benchmark/benchmark.h>

#include "libshape/render/camera.h"
#include "libshape/render/neg_iou_loss.h"
#include "libshape/render/soft_rasterize.h"
#include "libshape/template/load_template.h"

namespace {

void soft_forward_backward(benchmark::State& state) {
  Eigen::MatrixXd V;
  Eigen::MatrixXi F;
  shape::load_template("", V, F);
  V.col(0) *= 0.2;
  V.col(1) *= 0.15;
  V.col(2) *= 0.5;
  const int res = static_cast<int>(state.range(0));
  const auto cam = shape::look_at_camera(2.732, 30, 45, 15.0);
  const shape::SoftRasterSettings s{res, res, 1e-4 * (64.0 / res) * (64.0 / res), 1e-4};
  const std::vector<double> target(static_cast<size_t>(res) * res, 0.5);
  Eigen::MatrixXd g(V.rows(), 3);
  shape::SoftSilhouette sil;
  std::vector<double> dA;
  for (auto _ : state) {
    shape::soft_rasterize(V, F, cam, s, sil);
    benchmark::DoNotOptimize(shape::neg_iou_loss(sil.alpha, target, &dA));
    g.setZero();
    shape::soft_rasterize_backward(V, cam, sil, dA, g);
    benchmark::DoNotOptimize(g.data());
    state.counters["pairs"] = static_cast<double>(sil.pairs.size());
  }
}
BENCHMARK(soft_forward_backward)->Arg(64)->Arg(32)->Arg(128)->Unit(benchmark::kMicrosecond);

}  // namespace
