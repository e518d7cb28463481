#include "libshape/pca/top_components.h"

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "libshape/core/error.h"

namespace shape {

namespace {

// An orthonormal basis of the columns' span (d × b, d ≥ b).
Eigen::MatrixXd orthonormalize(const Eigen::MatrixXd& A) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
  return qr.householderQ() * Eigen::MatrixXd::Identity(A.rows(), A.cols());
}

}  // namespace

PcaModel fit_pca_top(const Eigen::MatrixXd& X, int r, const TopPcaOptions& options, int* iterations) {
  if (X.rows() < 1 || X.cols() < 1) throw Error("PCA: no samples");
  if (!X.allFinite()) throw Error("PCA: the data has NaN or infinite entries");
  if (r < 0)
    throw Error("PCA: the number of components must be non-negative (got " + std::to_string(r) + ")");
  if (options.block < r)
    throw Error("PCA: block " + std::to_string(options.block) + " is narrower than the " + std::to_string(r) +
                " components asked for");
  if (!(options.tolerance > 0)) throw Error("PCA: tolerance must be positive");
  if (options.max_iterations < 1) throw Error("PCA: max_iterations must be at least 1");
  if (iterations) *iterations = 0;

  PcaOptions dense;
  dense.max_components = r;
  dense.explained_variance = 1.0;
  const Eigen::Index n = X.rows(), d = X.cols(), b = options.block;
  if (b >= std::min(n, d) || r == 0) return fit_pca(X, dense);

  PcaModel m;
  m.mean = X.colwise().mean();
  const Eigen::MatrixXd Xc = X.rowwise() - m.mean;
  m.total_variance = Xc.squaredNorm() / static_cast<double>(n - 1);
  m.components.resize(0, d);
  m.variance.resize(0);
  m.variance_ratio.resize(0);
  if (!(m.total_variance > 0)) return m;

  // Uniform in [-1, 1) from the raw 64-bit stream: std::uniform_real_distribution is not the same on every
  // standard library, this is.
  std::mt19937_64 rng(options.seed);
  Eigen::MatrixXd Q(d, b);
  for (Eigen::Index j = 0; j < b; ++j)
    for (Eigen::Index i = 0; i < d; ++i) Q(i, j) = static_cast<double>(rng() >> 11) * 0x1.0p-52 - 1.0;
  Q = orthonormalize(Q);

  Eigen::VectorXd lambda;
  for (int it = 1; it <= options.max_iterations; ++it) {
    Eigen::MatrixXd W = Xc * Q;  // n × b
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(W.transpose() * W);
    // Ritz pairs by decreasing value.
    const Eigen::MatrixXd U = eig.eigenvectors().rowwise().reverse();
    lambda = eig.eigenvalues().reverse().cwiseMax(0.0);
    Q = Q * U;
    W = W * U;
    const Eigen::MatrixXd Z = Xc.transpose() * W;  // C Q
    bool converged = true;
    for (Eigen::Index i = 0; i < r && converged; ++i)
      converged = (Z.col(i) - lambda[i] * Q.col(i)).norm() <= options.tolerance * lambda[0];
    if (converged) {
      if (iterations) *iterations = it;
      // fit_pca's rule: the Ritz values, and the variance outside the block as one more direction (never
      // reached, as r ≤ block), so that the variances sum to the total.
      const Eigen::VectorXd ritz = lambda / static_cast<double>(n - 1);
      Eigen::VectorXd all(b + 1);
      all << ritz, std::max(0.0, m.total_variance - ritz.sum());
      const Eigen::Index k = select_components(all, n, dense);
      m.components = Q.leftCols(k).transpose();
      fix_component_signs(m.components);
      m.variance = ritz.head(k);
      m.variance_ratio = m.variance / m.total_variance;
      return m;
    }
    Q = orthonormalize(Z);
  }
  return fit_pca(X, dense);
}

}  // namespace shape
