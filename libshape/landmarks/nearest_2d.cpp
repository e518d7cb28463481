#include "libshape/landmarks/nearest_2d.h"

#include <cmath>

#include <flann/flann.hpp>

#include "libshape/core/error.h"

namespace shape {

void nearest_2d(const Eigen::MatrixXd& points, const Eigen::MatrixXd& queries, std::vector<int>& index,
                std::vector<double>& distance) {
  if (points.cols() != 2 || queries.cols() != 2) throw Error("nearest_2d: points and queries must be n×2");
  if (points.rows() == 0) throw Error("nearest_2d: no points to search");
  if (!points.allFinite() || !queries.allFinite()) throw Error("nearest_2d: a coordinate is not finite");
  index.assign(queries.rows(), -1);
  distance.assign(queries.rows(), 0.0);
  if (queries.rows() == 0) return;
  // FLANN wants row-major contiguous rows.
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;
  RowMajor p = points, q = queries;
  flann::Matrix<double> data(p.data(), p.rows(), 2), query(q.data(), q.rows(), 2);
  flann::Index<flann::L2_Simple<double>> tree(data, flann::KDTreeSingleIndexParams(10));
  tree.buildIndex();
  std::vector<size_t> idx(q.rows());
  std::vector<double> d2(q.rows());
  flann::Matrix<size_t> idx_m(idx.data(), q.rows(), 1);
  flann::Matrix<double> d2_m(d2.data(), q.rows(), 1);
  tree.knnSearch(query, idx_m, d2_m, 1, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED));
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    index[i] = static_cast<int>(idx[i]);
    distance[i] = std::sqrt(d2[i]);  // L2_Simple returns squared distances
  }
}

}  // namespace shape
