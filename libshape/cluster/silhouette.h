#pragma once
// Silhouette score of a clustering (Rousseeuw 1987), Euclidean, as scikit-learn's silhouette_score.
#include <Eigen/Core>

namespace shape {

// Mean over rows of (b - a) / max(a, b), where a is the mean distance to the other members of the row's
// cluster and b the smallest mean distance to another cluster's members; a row alone in its cluster scores
// 0. Range [-1, 1], higher = better separated. Requires 2 <= number of distinct labels <= n - 1.
// Throws shape::Error when labels.size() != X.rows() or the label count is out of that range.
double silhouette_score(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels);

}  // namespace shape
