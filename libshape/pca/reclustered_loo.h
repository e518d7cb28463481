#pragma once
// Leave-one-out divide-and-conquer with the clustering refitted in every fold: the strict protocol, where the
// held-out car takes part in nothing it is scored on (docs/shape_space.md, "The leave-one-out protocol").
#include <Eigen/Core>

#include "libshape/cluster/clustering.h"
#include "libshape/pca/pca.h"

namespace shape {

struct ReclusteredLoo {
  Eigen::VectorXd divide_conquer;  // n, mm: the car projected on its assigned cluster's basis
  Eigen::VectorXi cluster;         // n: the cluster (of its fold's clustering, numbered by size) it was given
  Eigen::VectorXi components;      // n: components of that basis
  Eigen::VectorXi smallest;        // n: size of the fold's smallest cluster
};

// For each row i of X (n × 3V, metres): k-means (cluster.k, cluster.kmeans) on normalize_shapes(X without
// row i, cluster.normalization); row i goes to the nearest centre in that same normalized space (a function
// of its shape alone, no choice by reconstruction error); that cluster's members get fit_cluster_pca (pca),
// with the other n − 1 rows as the shrinkage target; row i is projected on it. The fold's clustering,
// component count and basis never see row i. Cost: n k-means runs (each with its restarts).
// Throws shape::Error when X has fewer than cluster.k + 1 rows, or what kmeans or fit_cluster_pca throws.
ReclusteredLoo leave_one_out_reclustered(const Eigen::MatrixXd& X, const ClusterOptions& cluster,
                                         const PcaOptions& pca);

}  // namespace shape
