#include "libshape/deform/mean_box_shape.h"

#include <string>

#include "libshape/core/error.h"

namespace shape {

void mean_box_shape(const std::vector<Eigen::MatrixXd>& meshes, Eigen::MatrixXd& mean,
                    const std::vector<std::string>& names) {
  if (meshes.empty()) throw Error("mean_box_shape: no mesh");
  if (!names.empty() && names.size() != meshes.size())
    throw Error("mean_box_shape: " + std::to_string(names.size()) + " names for " +
                std::to_string(meshes.size()) + " meshes");
  const Eigen::Index n = meshes.front().rows();
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, 3);
  for (size_t j = 0; j < meshes.size(); ++j) {
    const Eigen::MatrixXd& V = meshes[j];
    const std::string which = names.empty() ? "mean_box_shape: mesh " + std::to_string(j) : names[j];
    if (V.rows() != n || V.cols() != 3 || n == 0)
      throw Error(which + " is " + std::to_string(V.rows()) + "×" + std::to_string(V.cols()) + ", expected " +
                  std::to_string(n) + "×3");
    if (!V.allFinite()) throw Error(which + " has NaN or infinite coordinates");
    const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
    const Eigen::RowVector3d extent = hi - lo;
    if (!(extent.minCoeff() > 0)) throw Error(which + " is flat along an axis");
    sum += ((V.rowwise() - 0.5 * (lo + hi)).array().rowwise() / extent.array()).matrix();
  }
  mean = sum / static_cast<double>(meshes.size());
}

}  // namespace shape
