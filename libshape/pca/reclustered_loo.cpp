#include "libshape/pca/reclustered_loo.h"

#include <algorithm>
#include <string>
#include <vector>

#include "libshape/cluster/kmeans.h"
#include "libshape/cluster/normalize_shapes.h"
#include "libshape/core/error.h"
#include "libshape/pca/cluster_pca.h"
#include "libshape/pca/leave_one_out.h"

namespace shape {
ReclusteredLoo leave_one_out_reclustered(const Eigen::MatrixXd& X, const ClusterOptions& cluster,
                                         const PcaOptions& pca) {
  const int n = static_cast<int>(X.rows());
  if (n < cluster.k + 1)
    throw Error("leave-one-out (reclustered): " + std::to_string(n) +
                " meshes for k = " + std::to_string(cluster.k) + " (needs k + 1)");
  const Eigen::MatrixXd Y = normalize_shapes(X, cluster.normalization);
  ReclusteredLoo out;
  out.divide_conquer.resize(n);
  out.cluster.resize(n);
  out.components.resize(n);
  out.smallest.resize(n);
  for (int i = 0; i < n; ++i) {
    std::vector<int> rest;
    for (int j = 0; j < n; ++j)
      if (j != i) rest.push_back(j);
    const KMeansResult km = kmeans(select_rows(Y, rest), cluster.k, cluster.kmeans);
    Eigen::Index c = 0;
    (km.centers.rowwise() - Y.row(i)).rowwise().squaredNorm().minCoeff(&c);
    std::vector<int> members;
    for (std::size_t a = 0; a < rest.size(); ++a)
      if (km.labels[static_cast<Eigen::Index>(a)] == c) members.push_back(rest[a]);
    const PcaModel m = fit_cluster_pca(select_rows(X, members), select_rows(X, rest), pca);
    out.divide_conquer[i] = mean_vertex_error_mm(X.row(i), m.reconstruct(m.project(X.row(i))));
    out.cluster[i] = static_cast<int>(c);
    out.components[i] = m.size();
    std::vector<int> size(cluster.k, 0);
    for (Eigen::Index a = 0; a < km.labels.size(); ++a) ++size[km.labels[a]];
    out.smallest[i] = *std::min_element(size.begin(), size.end());
  }
  return out;
}

}  // namespace shape
