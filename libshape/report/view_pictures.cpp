#include "libshape/report/view_pictures.h"

#include <algorithm>
#include <cstddef>
#include <cstdio>
#include <string>

#include "libshape/core/error.h"
#include "libshape/eval/silhouette_iou.h"

namespace shape {
namespace {

constexpr int kGap = 4;  // pixels between views

}  // namespace

void check_view_picture_size(int views, int resolution) {
  const double wide = static_cast<double>(views) * resolution + static_cast<double>(views - 1) * kGap;
  if (wide * resolution > kMaxViewPicturePixels)
    throw Error("view pictures: " + std::to_string(views) + " views of " + std::to_string(resolution) +
                "² pixels exceed " + std::to_string(static_cast<long>(kMaxViewPicturePixels)) +
                " pixels; ask for fewer views or a lower resolution");
}

Image worst_views_picture(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& cadV,
                          const Eigen::MatrixXi& cadF, const EvalOptions& options,
                          const std::vector<ViewIoU>& views, int count) {
  validate_eval_options(options);
  if (count < 1) throw Error("view pictures: count must be at least 1, got " + std::to_string(count));
  if (views.empty()) throw Error("view pictures: no per-view records");
  for (const ViewIoU& w : views)
    if (w.view < 0 || w.view >= options.views)
      throw Error("view pictures: view " + std::to_string(w.view) + " is not one of the evaluation's " +
                  std::to_string(options.views));
  std::vector<ViewIoU> worst = views;
  std::stable_sort(worst.begin(), worst.end(), [](const ViewIoU& a, const ViewIoU& b) {
    return a.iou < b.iou || (a.iou == b.iou && a.view < b.view);
  });
  worst.resize(std::min<size_t>(worst.size(), static_cast<size_t>(count)));
  const std::vector<Camera> cameras = cameras_around(cad_framing(cadV, cadF), options.views, options);
  const int res = options.resolution, gap = kGap;
  const int n = static_cast<int>(worst.size());
  check_view_picture_size(n, res);
  Image img(n * res + (n - 1) * gap, res, kViewGap);
  for (int k = 0; k < n; ++k) {
    const std::vector<SilhouettePixel> pixels =
        silhouette_pixels(V, F, cadV, cadF, cameras[static_cast<size_t>(worst[k].view)], res);
    Image panel(res, res, kViewNeither);  // its own picture, so that a caption wider than it is clipped
    for (int y = 0; y < res; ++y)
      for (int x = 0; x < res; ++x) {
        const SilhouettePixel p = pixels[static_cast<size_t>(y) * res + x];
        // Turned by 180°: the cameras' up is the frame's +y, the ground, so their images stand on the roof.
        if (p != SilhouettePixel::Neither)
          panel.set(res - 1 - x, res - 1 - y,
                    p == SilhouettePixel::Both    ? kViewBoth
                    : p == SilhouettePixel::OnlyA ? kViewMeshOnly
                                                  : kViewCadOnly);
      }
    char caption[96];
    std::snprintf(caption, sizeof caption, "view %d  az %.0f  el %.0f  IoU %.3f", worst[k].view,
                  worst[k].azimuth_deg, worst[k].elevation_deg, worst[k].iou);
    draw_text(panel, 3, 3, caption, kViewCaption);
    const int x0 = k * (res + gap);
    for (int y = 0; y < res; ++y)
      std::copy_n(panel.rgb.begin() + static_cast<std::ptrdiff_t>(y) * res * 3, res * 3,
                  img.rgb.begin() + (static_cast<std::ptrdiff_t>(y) * img.width + x0) * 3);
  }
  return img;
}

std::vector<std::filesystem::path> write_worst_view_pictures(const std::vector<CarEvaluation>& cars,
                                                             double scale, const EvalOptions& options,
                                                             const std::filesystem::path& dir, int count) {
  std::vector<std::filesystem::path> written;
  for (const CarEvaluation& car : cars) {
    if (!car.result) continue;
    if (car.views.empty())
      throw Error("'" + car.pair.mesh.string() + "': no per-view records to picture (evaluate per view)");
    Eigen::MatrixXd cadV, V;
    Eigen::MatrixXi cadF, F;
    read_evaluated_pair(car.pair, scale, cadV, cadF, V, F);
    const std::filesystem::path path = dir / (car.pair.name + ".png");
    try {
      write_png(path, worst_views_picture(V, F, cadV, cadF, options, car.views, count));
    } catch (const Error& e) {
      const std::string what = e.what();
      throw Error(what.find(path.string()) == std::string::npos ? "'" + path.string() + "': " + what : what);
    }
    written.push_back(path);
  }
  return written;
}

}  // namespace shape
