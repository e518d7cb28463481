#include "libshape/render/neg_iou_loss.h"

#include "libshape/core/error.h"
#include "libshape/render/soft_rasterize_simd.h"

namespace shape {

double neg_iou_loss(const std::vector<double>& alpha, const std::vector<double>& target,
                    std::vector<double>* dL_dalpha, double gradient_scale) {
  if (alpha.size() != target.size()) throw Error("neg_iou_loss: silhouette and target differ in size");
  double inter = 0, uni = 0;
  detail::iou_sums_simd(alpha.size(), alpha.data(), target.data(), inter, uni);
  uni += 1e-6;
  if (dL_dalpha) {
    dL_dalpha->resize(alpha.size());
    detail::iou_gradient_simd(alpha.size(), target.data(), inter, uni, gradient_scale / (uni * uni),
                              dL_dalpha->data());
  }
  return 1.0 - inter / uni;
}

}  // namespace shape
