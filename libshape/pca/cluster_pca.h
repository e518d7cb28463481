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
// r = the number of components, by fit_pca's rule on S's eigenvalues (the fewest reaching
// options.explained_variance of S's trace, at most options.max_components, never a direction of negligible
// variance; fit_pca's members − 1 cap does not apply where tau > 0, since S then has rank up to
// (m − 1) + (n − 1)). The components are
//   - where the cluster has at least r directions of its own: S's r leading eigenvectors;
//   - where it has q < r (m − 1 < r, a small cluster): its own q principal directions first, so that it
//     still represents its members exactly, then the r − q leading eigenvectors of S restricted to their
//     orthogonal complement (where the cluster has no variance, S is the set's covariance there).
// variance = S along each component (vᵀ S v: S's eigenvalues in the first case, not sorted in the second),
// variance_ratio = variance / trace S, total_variance = trace S. Each component's largest-magnitude entry is
// positive. tau = 0 is fit_pca(Xk, options) bit for bit (Xall is then not read). The set's weight in a large
// cluster, tau / (m − 1 + tau), falls as the cluster grows: at tau = 40 a cluster of 33 takes 56 % of its
// covariance from the set, one of 11 takes 80 %.
// Throws shape::Error when Xk or Xall is empty or non-finite, their column counts differ, tau is negative or
// not finite, or what fit_pca throws.
PcaModel fit_cluster_pca(const Eigen::MatrixXd& Xk, const Eigen::MatrixXd& Xall, const PcaOptions& options);

}  // namespace shape
