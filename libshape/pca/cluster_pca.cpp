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
    Z.bottomRows(n) =
        (Xall.rowwise() - Xall.colwise().mean()) * std::sqrt(tau / (static_cast<double>(n - 1) * denom));
  else
    Z.bottomRows(n).setZero();  // one sample has no covariance
  Eigen::BDCSVD<Eigen::MatrixXd> svd(Z, Eigen::ComputeThinV);
  const Eigen::VectorXd all = svd.singularValues().array().square();
  m.total_variance = all.sum();
  if (!(m.total_variance > 0)) return m;
  // Z's rows bound S's rank; select_components' samples − 1 cap is then no cap.
  const Eigen::Index r = select_components(all, Z.rows() + 1, options);
  // A cluster with fewer directions of its own than slots keeps them all, so that it still represents its
  // members exactly, and the set fills the remaining slots where the cluster has no variance at all.
  const PcaModel own = [&] {
    PcaOptions every = options;
    every.explained_variance = 1.0;
    every.max_components = static_cast<int>(r);
    return fit_pca(Xk, every);
  }();
  Eigen::MatrixXd B(r, Xk.cols());
  if (own.size() >= r) {
    B = svd.matrixV().leftCols(r).transpose();
  } else {
    const Eigen::MatrixXd& Q = own.components;  // orthonormal rows
    const Eigen::MatrixXd Zc = Z - (Z * Q.transpose()) * Q;
    Eigen::BDCSVD<Eigen::MatrixXd> fill(Zc, Eigen::ComputeThinV);
    B.topRows(Q.rows()) = Q;
    B.bottomRows(r - Q.rows()) = fill.matrixV().leftCols(r - Q.rows()).transpose();
  }
  fix_component_signs(B);
  m.components = B;
  m.variance = (Z * B.transpose()).colwise().squaredNorm().transpose();  // S along each component
  m.variance_ratio = m.variance / m.total_variance;
  return m;
}

}  // namespace shape
