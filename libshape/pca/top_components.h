#pragma once
// The leading few principal components of many stacked meshes, without a full SVD: block subspace iteration
// on the centred data with a Rayleigh-Ritz step and a residual test (docs/inspect.md, "Overview", for its
// cost against fit_pca's BDCSVD).
#include <Eigen/Core>

#include "libshape/pca/pca.h"

namespace shape {

struct TopPcaOptions {
  // Width of the iterated subspace (≥ r). Each iteration shrinks the error of component i by about
  // (σ_{block+1} / σ_i)², so a block wider than r converges fast even where σ_r and σ_{r+1} are close.
  int block = 12;
  // Converged when every one of the r Ritz pairs (λ_i, v_i) of C = Xcᵀ Xc has ‖C v_i − λ_i v_i‖ ≤
  // tolerance · λ_1. Then λ_i is within tolerance · λ_1 of an eigenvalue, and v_i within an angle of
  // tolerance · λ_1 / gap_i of its eigenvector (gap_i: the distance from λ_i to the other eigenvalues).
  double tolerance = 1e-10;
  int max_iterations = 100;
  unsigned seed = 0;  // of the starting subspace: the same X gives the same bits
};

// The first r principal components of the n rows of X (n × d), as fit_pca gives them with max_components =
// r and explained_variance = 1: mean (1 × d), components (r' × d, orthonormal rows by decreasing variance,
// each signed so that its largest-magnitude entry is positive), variance (r', divisor n − 1),
// variance_ratio and total_variance (the sum over all d directions), where r' = min(r, n − 1, the number of
// directions of non-negligible variance). Where X is small (options.block ≥ min(n, d)) or the iteration has
// not converged after options.max_iterations, the answer is fit_pca's (exact, but O(n d min(n, d))).
// `iterations` (may be null) receives the iterations run, 0 where fit_pca answered.
// Throws shape::Error on an empty or non-finite X, r < 0, options.block < r, options.tolerance ≤ 0 or
// options.max_iterations < 1.
PcaModel fit_pca_top(const Eigen::MatrixXd& X, int r, const TopPcaOptions& options = {},
                     int* iterations = nullptr);

}  // namespace shape
