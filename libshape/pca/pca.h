#pragma once
// Principal component analysis of stacked meshes (rows of X), through Eigen's SVD.
#include <Eigen/Core>

namespace shape {

struct PcaOptions {
  int max_components = 10;  // GSNet's cap
  // Keep the fewest leading components whose cumulative explained-variance ratio reaches this (0, 1].
  // Default chosen by the leave-one-out sweep in docs/shape_space.md.
  double explained_variance = 0.95;
  // Prior cars of the whole set's covariance mixed into each cluster's (fit_cluster_pca, cluster_pca.h);
  // 0 = each cluster on its own (GSNet's design). fit_pca fits one set and does not read it. Default chosen
  // by the leave-one-out sweep in docs/shape_space.md ("Shrinkage toward the set").
  double shrinkage = 40;
};

struct PcaModel {
  Eigen::RowVectorXd mean;         // 1 × d
  Eigen::MatrixXd components;      // r × d, orthonormal rows, by decreasing variance
  Eigen::VectorXd variance;        // r: sample variance (divisor n − 1) along each component
  Eigen::VectorXd variance_ratio;  // r: variance / total_variance
  double total_variance = 0;       // sum over all directions (0 for a single sample)

  int size() const { return static_cast<int>(components.rows()); }
  Eigen::MatrixXd project(const Eigen::MatrixXd& X) const;      // n × r coefficients of rows of X
  Eigen::MatrixXd reconstruct(const Eigen::MatrixXd& C) const;  // n × d from n × r coefficients
};

// How many leading components fit_pca keeps, given all variances in decreasing order (their sum is the
// total) from `samples` rows: the rule described at fit_pca.
int select_components(const Eigen::VectorXd& variances, Eigen::Index samples, const PcaOptions& options);

// fit_pca's sign convention, applied in place to components (r × d, one per row): each row is negated where
// its entry of largest magnitude is negative, so that equal subspaces give equal components.
void fix_component_signs(Eigen::MatrixXd& components);

// Fits mean and basis to the n rows of X. r = the fewest components reaching options.explained_variance,
// capped by options.max_components and n − 1, and never a direction of (numerically) zero variance. Each
// component's sign makes its largest-magnitude entry positive, so the basis is reproducible.
// Throws shape::Error on an empty or non-finite X, max_components < 0 or explained_variance outside (0, 1].
PcaModel fit_pca(const Eigen::MatrixXd& X, const PcaOptions& options = {});

}  // namespace shape
