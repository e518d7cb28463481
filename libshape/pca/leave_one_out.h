#pragma once
// Leave-one-out shape-space comparison (GSNet's Table: retrieval vs one PCA vs divide-and-conquer): how well
// each car is represented by a space built without it.
#include <vector>

#include <Eigen/Core>

#include "libshape/pca/pca.h"

namespace shape {

// Mean per-vertex Euclidean distance between two flattened meshes (x0 y0 z0 x1 ...), in millimetres when
// the coordinates are metres. Throws shape::Error when the lengths differ or are not 3 per vertex.
double mean_vertex_error_mm(const Eigen::RowVectorXd& a, const Eigen::RowVectorXd& b);

// The given rows of X, in that order (|rows| × X.cols()); indices are not checked.
Eigen::MatrixXd select_rows(const Eigen::MatrixXd& X, const std::vector<int>& rows);

// Above this many cars the shrunk divide-and-conquer folds are not computed (leave_one_out_comparison).
constexpr int kMaxShrunkFoldModels = 400;

struct LooComparison {
  // Per row of X, millimetres; NaN where undefined (divide-and-conquer for a car alone in its cluster) or
  // not computed (divide-and-conquer with shrinkage over more than kMaxShrunkFoldModels cars).
  Eigen::VectorXd retrieval;          // the closest other car (by this same error: the best retrieval can do)
  Eigen::VectorXd single_pca;         // one PCA over all other cars, single_components components
  Eigen::VectorXd divide_conquer;     // its cluster's PCA refitted without it (fit_cluster_pca, same
                                      // options; with shrinkage, toward the other cars' covariance)
  Eigen::VectorXi divide_components;  // components the refitted cluster basis kept, per row
  int single_components = 0;          // = sum over clusters of the components fitted on all members
  // In-sample (the car is in the data its space was fitted to): the optimistic figure a training-set
  // evaluation reports, kept beside the honest one to show the gap.
  Eigen::VectorXd single_pca_fit;
  Eigen::VectorXd divide_conquer_fit;
};

// X: n × 3V meshes in metres; labels: cluster per row in [0, k). Cars are projected (least squares) onto the
// refitted basis; the cluster of the held-out car is taken as known, as in GSNet's comparison (the held-out
// car took part in the clustering `labels` came from; leave_one_out_reclustered does not). Each fold
// equals refitting fit_pca without the car (up to rounding) but costs O(n d + n^2) after one O(n^2 d + n^3)
// decomposition per space (d = X.cols()), so the whole comparison is O(n^2 d + n^3), not O(n^4); with
// options.shrinkage > 0 each divide-and-conquer fold is an explicit fit_cluster_pca (O(n^3) per fold in the
// set's span, O(n^4) in all), so above kMaxShrunkFoldModels cars those folds are left out (NaN), which keeps
// the comparison under a few minutes (docs/shape_space.md; shrinkage 0 keeps the downdate for any size).
// Throws shape::Error when labels do not match X, a label is negative, or X has fewer than 2 rows.
LooComparison leave_one_out_comparison(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                       const PcaOptions& options = {});

}  // namespace shape
