#pragma once
// One cluster's PCA with its covariance shrunk toward the whole set's: a small cluster cannot learn more
// directions than it has members, and the few it learns are noisy, so it borrows the set's shape variation
// in proportion to how little data it has (docs/shape_space.md, "Shrinkage toward the set").
#include <Eigen/Core>

#include "libshape/pca/pca.h"

namespace shape {

// Fits a mean and basis to a cluster. Xk (m × d): the cluster's members; Xall (n × d): the set the
// shrinkage target comes from (the members among them; in a leave-one-out fold, the fold's training cars
// only). tau = options.shrinkage, in prior cars:
//   mean = Xk's mean (not shrunk),
//   S    = (Ykᵀ Yk + tau · Cg) / (m − 1 + tau),   Yk = Xk centred, Cg = the covariance of Xall (divisor n − 1),
// components = the leading eigenvectors of S by fit_pca's rule (the fewest reaching
// options.explained_variance of S's trace, at most options.max_components, never a direction of negligible
// variance) — the members − 1 cap of fit_pca does not apply where tau > 0, since S then has rank up to
// (m − 1) + (n − 1). variance = S's eigenvalues along the components, variance_ratio = variance / trace S,
// total_variance = trace S. Each component's largest-magnitude entry is positive. tau = 0 is fit_pca(Xk,
// options) bit for bit (Xall is then not read). The weight of the set, tau / (m − 1 + tau), falls as the
// cluster grows: a cluster of 6 at tau = 40 takes 89 % of its covariance from the set, one of 33 takes 56 %.
// Throws shape::Error when Xk or Xall is empty or non-finite, their column counts differ, tau is negative or
// not finite, or what fit_pca throws.
PcaModel fit_cluster_pca(const Eigen::MatrixXd& Xk, const Eigen::MatrixXd& Xall, const PcaOptions& options);

}  // namespace shape
