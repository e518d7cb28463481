#include "libshape/pca/cluster_pca.h"

#include <cmath>
#include <string>

#include <Eigen/SVD>

#include "libshape/core/error.h"

namespace shape {

PcaModel fit_cluster_pca(const Eigen::MatrixXd& Xk, const Eigen::MatrixXd& Xall, const PcaOptions& options) {
  const double tau = options.shrinkage;
  if (!(std::isfinite(tau) && tau >= 0))
    throw Error("cluster PCA: shrinkage must be a finite number >= 0 (got " + std::to_string(tau) + ")");
  if (tau == 0) return fit_pca(Xk, options);
  if (Xk.rows() < 1 || Xall.rows() < 1) throw Error("cluster PCA: no samples");
  if (Xk.cols() != Xall.cols())
    throw Error("cluster PCA: the cluster has " + std::to_string(Xk.cols()) + " columns, the set " +
                std::to_string(Xall.cols()));
  if (!Xk.allFinite() || !Xall.allFinite()) throw Error("cluster PCA: the data has NaN or infinite entries");
  // fit_pca checks the remaining options; with one sample it returns the mean and no components.
  PcaModel m = fit_pca(Xk.topRows(1), options);
  m.mean = Xk.colwise().mean();

  // S = Zᵀ Z for Z = [Yk; sqrt(tau / (n − 1)) Yall] / sqrt(m − 1 + tau): S's eigenvectors are Z's right
  // singular vectors, from an SVD of (m + n) × d instead of a d × d eigenproblem.
  const Eigen::Index mk = Xk.rows(), n = Xall.rows();
  const double denom = static_cast<double>(mk - 1) + tau;
  Eigen::MatrixXd Z(mk + n, Xk.cols());
  Z.topRows(mk) = (Xk.rowwise() - m.mean) / std::sqrt(denom);
  if (n > 1)
    Z.bottomRows(n) = (Xall.rowwise() - Xall.colwise().mean()) *
                      std::sqrt(tau / (static_cast<double>(n - 1) * denom));
  else
    Z.bottomRows(n).setZero();  // one sample has no covariance
  Eigen::BDCSVD<Eigen::MatrixXd> svd(Z, Eigen::ComputeThinV);
  const Eigen::VectorXd all = svd.singularValues().array().square();
  m.total_variance = all.sum();
  if (!(m.total_variance > 0)) return m;
  // Z's rows bound S's rank; select_components' samples − 1 cap is then no cap.
  const Eigen::Index r = select_components(all, Z.rows() + 1, options);
  m.components = svd.matrixV().leftCols(r).transpose();
  fix_component_signs(m.components);
  m.variance = all.head(r);
  m.variance_ratio = m.variance / m.total_variance;
  return m;
}

}  // namespace shape
