#pragma once
// SoftRas's silhouette loss: 1 − IoU of a soft silhouette A against a target mask T,
//   L = 1 − Σ A·T / (Σ (A + T − A·T) + 1e-6),
// with its gradient dL/dA_i = −(T_i·U − I·(1 − T_i)) / U² (I the intersection, U the union).
#include <vector>

namespace shape {

// Returns L; when dL_dalpha is not null it is resized to A's size and filled with dL/dA, scaled by
// `gradient_scale` (e.g. 1/views for a mean over views). Throws shape::Error when A and T differ in size.
double neg_iou_loss(const std::vector<double>& alpha, const std::vector<double>& target,
                    std::vector<double>* dL_dalpha = nullptr, double gradient_scale = 1.0);

}  // namespace shape
