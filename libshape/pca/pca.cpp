#include "libshape/pca/pca.h"

#include <algorithm>

#include <Eigen/SVD>

#include "libshape/core/error.h"

namespace shape {

Eigen::MatrixXd PcaModel::project(const Eigen::MatrixXd& X) const {
  return (X.rowwise() - mean) * components.transpose();
}

Eigen::MatrixXd PcaModel::reconstruct(const Eigen::MatrixXd& C) const {
  return (C * components).rowwise() + mean;
}

void fix_component_signs(Eigen::MatrixXd& components) {
  for (Eigen::Index i = 0; i < components.rows(); ++i) {
    Eigen::Index arg;
    components.row(i).cwiseAbs().maxCoeff(&arg);
    if (components(i, arg) < 0) components.row(i) *= -1;
  }
}

int select_components(const Eigen::VectorXd& variances, Eigen::Index samples, const PcaOptions& options) {
  const double total = variances.sum();
  if (variances.size() == 0 || !(total > 0)) return 0;
  const Eigen::Index cap = std::min<Eigen::Index>({options.max_components, samples - 1, variances.size()});
  // A direction carrying a negligible share of the variance is an artefact of rounding, not a shape mode.
  const double negligible = 1e-12 * variances[0];
  Eigen::Index r = 0;
  double cumulative = 0;
  while (r < cap && variances[r] > negligible && cumulative < options.explained_variance * total)
    cumulative += variances[r++];
  return static_cast<int>(r);
}

PcaModel fit_pca(const Eigen::MatrixXd& X, const PcaOptions& options) {
  if (X.rows() < 1 || X.cols() < 1) throw Error("PCA: no samples");
  if (!X.allFinite()) throw Error("PCA: the data has NaN or infinite entries");
  if (options.max_components < 0) throw Error("PCA: max_components must be non-negative");
  if (!(options.explained_variance > 0 && options.explained_variance <= 1))
    throw Error("PCA: explained_variance must be in (0, 1] (got " +
                std::to_string(options.explained_variance) + ")");

  PcaModel m;
  m.mean = X.colwise().mean();
  const Eigen::Index n = X.rows();
  m.components.resize(0, X.cols());
  m.variance.resize(0);
  m.variance_ratio.resize(0);
  if (n < 2) return m;

  const Eigen::MatrixXd Xc = X.rowwise() - m.mean;
  Eigen::BDCSVD<Eigen::MatrixXd> svd(Xc, Eigen::ComputeThinV);
  const Eigen::VectorXd all = svd.singularValues().array().square() / static_cast<double>(n - 1);
  m.total_variance = all.sum();
  if (!(m.total_variance > 0)) return m;

  const Eigen::Index r = select_components(all, n, options);
  m.components = svd.matrixV().leftCols(r).transpose();
  fix_component_signs(m.components);
  m.variance = all.head(r);
  m.variance_ratio = m.variance / m.total_variance;
  return m;
}

}  // namespace shape
