#include "libshape/pca/leave_one_out.h"

#include <algorithm>
#include <limits>
#include <string>

#include "libshape/core/error.h"

namespace shape {
namespace {

Eigen::MatrixXd rows_except(const Eigen::MatrixXd& X, const std::vector<int>& rows, int skip) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()) - (skip >= 0 ? 1 : 0), X.cols());
  Eigen::Index r = 0;
  for (int i : rows)
    if (i != skip) out.row(r++) = X.row(i);
  return out;
}

double projection_error_mm(const PcaModel& m, const Eigen::RowVectorXd& x) {
  return mean_vertex_error_mm(x, m.reconstruct(m.project(x)));
}

}  // namespace

double mean_vertex_error_mm(const Eigen::RowVectorXd& a, const Eigen::RowVectorXd& b) {
  if (a.size() != b.size() || a.size() % 3 != 0 || a.size() == 0)
    throw Error("mesh error: flattened meshes of " + std::to_string(a.size()) + " and " + std::to_string(b.size()) +
                " values");
  const Eigen::Index nv = a.size() / 3;
  double sum = 0;
  for (Eigen::Index v = 0; v < nv; ++v) sum += (a.segment<3>(3 * v) - b.segment<3>(3 * v)).norm();
  return 1000.0 * sum / static_cast<double>(nv);
}

LooComparison leave_one_out_comparison(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                       const PcaOptions& options) {
  const int n = static_cast<int>(X.rows());
  if (labels.size() != n)
    throw Error("leave-one-out: " + std::to_string(labels.size()) + " labels for " + std::to_string(n) + " meshes");
  if (n < 2) throw Error("leave-one-out: needs at least 2 meshes");
  if (labels.minCoeff() < 0) throw Error("leave-one-out: negative cluster label");
  const int k = labels.maxCoeff() + 1;
  std::vector<std::vector<int>> members(k);
  for (int i = 0; i < n; ++i) members[labels[i]].push_back(i);

  LooComparison out;
  out.divide_conquer_fit.resize(n);
  for (const auto& rows : members) {
    if (rows.empty()) continue;
    const PcaModel m = fit_pca(rows_except(X, rows, -1), options);
    out.single_components += m.size();
    for (int i : rows) out.divide_conquer_fit[i] = projection_error_mm(m, X.row(i));
  }
  out.retrieval.resize(n);
  out.single_pca.resize(n);
  out.divide_conquer.resize(n);
  out.divide_components.resize(n);

  PcaOptions single = options;
  single.max_components = out.single_components;
  single.explained_variance = 1.0;  // exactly single_components (unless the data has fewer directions)
  std::vector<int> everyone(n);
  for (int i = 0; i < n; ++i) everyone[i] = i;
  const PcaModel global = fit_pca(X, single);
  out.single_pca_fit.resize(n);
  for (int i = 0; i < n; ++i) out.single_pca_fit[i] = projection_error_mm(global, X.row(i));

#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < n; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j)
      if (j != i) best = std::min(best, mean_vertex_error_mm(X.row(i), X.row(j)));
    out.retrieval[i] = best;
    out.single_pca[i] = projection_error_mm(fit_pca(rows_except(X, everyone, i), single), X.row(i));
    const auto& rows = members[labels[i]];
    if (rows.size() < 2) {
      out.divide_conquer[i] = std::numeric_limits<double>::quiet_NaN();
      out.divide_components[i] = 0;
    } else {
      const PcaModel m = fit_pca(rows_except(X, rows, i), options);
      out.divide_conquer[i] = projection_error_mm(m, X.row(i));
      out.divide_components[i] = m.size();
    }
  }
  return out;
}

}  // namespace shape
