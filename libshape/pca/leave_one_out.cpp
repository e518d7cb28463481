#include "libshape/pca/leave_one_out.h"

#include <algorithm>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>

#include "libshape/core/error.h"
#include "libshape/pca/cluster_pca.h"

namespace shape {
namespace {

// mean_vertex_error_mm on raw storage, so the retrieval's n^2 pairs read contiguous columns of X^T instead
// of copying strided rows of X.
double vertex_error_mm(const double* a, const double* b, Eigen::Index nv) {
  double sum = 0;
  using V3 = Eigen::Map<const Eigen::Vector3d>;
  for (Eigen::Index v = 0; v < nv; ++v) sum += (V3(a + 3 * v) - V3(b + 3 * v)).norm();
  return 1000.0 * sum / static_cast<double>(nv);
}

double projection_error_mm(const PcaModel& m, const Eigen::RowVectorXd& x) {
  return mean_vertex_error_mm(x, m.reconstruct(m.project(x)));
}

// Leave-one-out folds by a rank-one downdate. A fold's PCA only serves to project one car. The fold's scatter
// matrix is the whole set's minus rho z z^T (z = the held-out row minus the set's mean, rho = n / (n − 1)),
// so in the eigenbasis of the set's centred Gram matrix (one decomposition for all folds) it is
// diag(lambda) − rho c c^T, with c the held-out row's coordinates. Its leading eigenpairs are the roots of
// the secular equation 1 = rho sum_k c_k^2 / (lambda_k − mu), one per interval between adjacent poles, and
// eigenvectors (c_k / (lambda_k − mu))_k: O(n) per root and iteration instead of an O(n^3) decomposition per
// fold. Same subspace and component rule as fit_pca on the fold, so the same error up to rounding.
class DowndateFolds {
 public:
  DowndateFolds(const Eigen::MatrixXd& X, const std::vector<int>& rows) : Y_(select_rows(X, rows)) {
    Y_.rowwise() -= Y_.colwise().mean();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Y_ * Y_.transpose());
    lambda_ = eig.eigenvalues().reverse().cwiseMax(0.0);
    U_ = eig.eigenvectors().rowwise().reverse();
  }

  // Error (mm) of rows[held] projected on the PCA of the other rows; *components (where given) gets the
  // number of components kept.
  double error_mm(Eigen::Index held, const PcaOptions& options, int* components = nullptr) const {
    const Eigen::Index n = Y_.rows(), m = n - 1;
    const double rho = static_cast<double>(n) / static_cast<double>(m);
    const Eigen::VectorXd c = U_.row(held).transpose().cwiseProduct(lambda_.cwiseSqrt());
    const double cnorm = c.norm();
    const double eps = std::numeric_limits<double>::epsilon();
    // Poles whose coordinate is negligible stay eigenvalues (eigenvector e_k, orthogonal to c); a pole
    // (numerically) equal to the previous one gives its weight to it, leaving an eigenvalue there whose
    // eigenvector is orthogonal to c.
    std::vector<Eigen::Index> poles;    // secular poles, decreasing
    std::vector<double> weight;         // rho c_k^2 summed over merged poles
    std::vector<double> still;          // unchanged eigenvalues, decreasing
    std::vector<Eigen::Index> still_k;  // their index k, or -1 where orthogonal to c without being e_k
    const double tiny = 4 * eps * std::max(lambda_[0], std::numeric_limits<double>::min());
    for (Eigen::Index k = 0; k < n; ++k) {
      if (rho * std::abs(c[k]) * cnorm <= tiny) {
        still.push_back(lambda_[k]);
        still_k.push_back(k);
      } else if (!poles.empty() && lambda_[poles.back()] - lambda_[k] <= tiny) {
        weight.back() += rho * c[k] * c[k];
        still.push_back(lambda_[k]);
        still_k.push_back(-1);
      } else {
        poles.push_back(k);
        weight.push_back(rho * c[k] * c[k]);
      }
    }
    const std::size_t q = poles.size();
    // Root j of the secular equation, in (pole j+1, pole j) (below the last pole for j = q − 1), returned as
    // an origin (a pole) plus an offset so that lambda_k − mu = (lambda_k − origin) − offset keeps its
    // relative accuracy near the origin.
    auto root = [&](std::size_t j, double* origin) {
      const double hi = lambda_[poles[j]];
      const double lo = j + 1 < q ? lambda_[poles[j + 1]] : hi - rho * cnorm * cnorm;
      auto f = [&](double o, double t) {
        double s = 0;
        for (std::size_t p = 0; p < q; ++p) s += weight[p] / ((lambda_[poles[p]] - o) - t);
        return 1.0 - s;
      };
      const double mid = 0.5 * (lo + hi);
      double a, b;            // the root is at origin + t, t in (a, b)
      if (f(mid, 0.0) > 0) {  // f decreases from +inf at lo to −inf at hi
        *origin = hi;
        a = mid - hi;
        b = 0;
      } else {
        *origin = lo;
        a = 0;
        b = mid - lo;
      }
      for (int it = 0; it < 2000; ++it) {
        const double t = 0.5 * (a + b);
        if (t <= a || t >= b) break;
        (f(*origin, t) > 0 ? a : b) = t;
      }
      return 0.5 * (a + b);
    };
    // Eigenvalues in decreasing order, merging roots and unchanged eigenvalues, through fit_pca's rule.
    struct Pair {
      double value;
      double origin, offset;  // a root: mu = origin + offset
      Eigen::Index k;         // an unchanged eigenvalue: its index, or -1
      bool is_root;
    };
    std::vector<Pair> top;
    std::size_t next_root = 0, next_still = 0;
    double root_origin = 0, root_offset = 0;
    bool have_root = false;
    auto next = [&]() {
      if (!have_root && next_root < q) {
        root_offset = root(next_root, &root_origin);
        have_root = true;
      }
      const double rv = have_root ? root_origin + root_offset : -std::numeric_limits<double>::infinity();
      if (have_root && (next_still >= still.size() || rv >= still[next_still])) {
        have_root = false;
        ++next_root;
        return Pair{std::max(rv, 0.0), root_origin, root_offset, -1, true};
      }
      const Pair p{std::max(still[next_still], 0.0), 0, 0, still_k[next_still], false};
      ++next_still;
      return p;
    };
    double trace = -rho * cnorm * cnorm;
    for (Eigen::Index k = 0; k < n; ++k) trace += lambda_[k];
    const double scale = 1.0 / static_cast<double>(std::max<Eigen::Index>(m - 1, 1));
    const double total = std::max(trace, 0.0) * scale;
    const Eigen::Index cap = std::min<Eigen::Index>(options.max_components, m - 1);
    int r = 0;
    if (total > 0 && n > 1) {
      double cumulative = 0, negligible = 0;
      while (r < cap && cumulative < options.explained_variance * total) {
        const Pair p = next();
        if (r == 0) negligible = 1e-12 * p.value * scale;
        if (!(p.value * scale > negligible)) break;
        cumulative += p.value * scale;
        top.push_back(p);
        ++r;
      }
    }
    if (components) *components = r;
    // Projection of c onto the kept eigenvectors, as g_k c_k per coordinate.
    Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd inv(n);
    for (const Pair& p : top) {
      if (!p.is_root) {
        if (p.k >= 0) g[p.k] = 1;
        continue;
      }
      double dot = 0, norm2 = 0;
      inv.setZero();
      for (std::size_t pi = 0; pi < q; ++pi) {
        // Every coordinate merged into this pole shares its denominator.
        const Eigen::Index k0 = poles[pi];
        const Eigen::Index k1 = pi + 1 < q ? poles[pi + 1] : n;
        for (Eigen::Index k = k0; k < k1; ++k) {
          if (rho * std::abs(c[k]) * cnorm <= tiny) continue;
          inv[k] = 1.0 / ((lambda_[k] - p.origin) - p.offset);
          dot += c[k] * c[k] * inv[k];
          norm2 += c[k] * c[k] * inv[k] * inv[k];
        }
      }
      g += (dot / norm2) * inv;
    }
    // Residual of the held-out row against the fold mean, (I − P)(y − mean_fold) = rho (z − V P c), with
    // V_k = Y^T U_k / sqrt(lambda_k) and (P c)_k = g_k c_k = g_k sqrt(lambda_k) U_held,k.
    const Eigen::VectorXd w = U_ * g.cwiseProduct(U_.row(held).transpose());
    const Eigen::RowVectorXd e = rho * (Y_.row(held) - w.transpose() * Y_);
    return mean_vertex_error_mm(e, Eigen::RowVectorXd::Zero(e.size()));
  }

 private:
  Eigen::MatrixXd Y_;       // rows centred on their mean
  Eigen::VectorXd lambda_;  // eigenvalues of Y Y^T, decreasing, clipped at 0
  Eigen::MatrixXd U_;       // its eigenvectors, as columns
};

// An orthonormal basis (d × q, columns) of the span of X's rows about their mean, and each row's
// coordinates in it (n × q): X.row(i) − mean = coordinates.row(i) · basisᵀ, to rounding.
struct RowSpan {
  Eigen::MatrixXd basis, coordinates;
};

RowSpan row_span(const Eigen::MatrixXd& X) {
  const Eigen::MatrixXd Y = X.rowwise() - X.colwise().mean();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Y * Y.transpose());
  const Eigen::VectorXd& lambda = eig.eigenvalues();  // increasing
  const double floor = 1e-13 * std::max(lambda.maxCoeff(), 0.0);
  Eigen::Index q = 0;
  while (q < lambda.size() && lambda[lambda.size() - 1 - q] > floor) ++q;
  RowSpan s;
  const Eigen::MatrixXd U = eig.eigenvectors().rightCols(q);
  const Eigen::ArrayXd root = lambda.tail(q).array().sqrt();
  s.basis = (Y.transpose() * U).array().rowwise() / root.transpose();
  s.coordinates = U.array().rowwise() * root.transpose();
  return s;
}

}  // namespace

Eigen::MatrixXd select_rows(const Eigen::MatrixXd& X, const std::vector<int>& rows) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), X.cols());
  for (std::size_t r = 0; r < rows.size(); ++r) out.row(static_cast<Eigen::Index>(r)) = X.row(rows[r]);
  return out;
}

double mean_vertex_error_mm(const Eigen::RowVectorXd& a, const Eigen::RowVectorXd& b) {
  if (a.size() != b.size() || a.size() % 3 != 0 || a.size() == 0)
    throw Error("mesh error: flattened meshes of " + std::to_string(a.size()) + " and " +
                std::to_string(b.size()) + " values");
  return vertex_error_mm(a.data(), b.data(), a.size() / 3);
}

LooComparison leave_one_out_comparison(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels,
                                       const PcaOptions& options) {
  const int n = static_cast<int>(X.rows());
  if (labels.size() != n)
    throw Error("leave-one-out: " + std::to_string(labels.size()) + " labels for " + std::to_string(n) +
                " meshes");
  if (n < 2) throw Error("leave-one-out: needs at least 2 meshes");
  if (labels.minCoeff() < 0) throw Error("leave-one-out: negative cluster label");
  const int k = labels.maxCoeff() + 1;
  std::vector<std::vector<int>> members(k);
  for (int i = 0; i < n; ++i) members[labels[i]].push_back(i);

  LooComparison out;
  out.divide_conquer_fit.resize(n);
  for (const auto& rows : members) {
    if (rows.empty()) continue;
    const PcaModel m = fit_cluster_pca(select_rows(X, rows), X, options);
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
  const DowndateFolds folds(X, everyone);
  std::vector<DowndateFolds> cluster_folds;
  std::vector<int> fold_of(k, -1), local(n);
  for (int c = 0; c < k; ++c) {
    for (std::size_t a = 0; a < members[c].size(); ++a) local[members[c][a]] = static_cast<int>(a);
    if (members[c].size() < 2 || options.shrinkage > 0) continue;
    fold_of[c] = static_cast<int>(cluster_folds.size());
    cluster_folds.emplace_back(X, members[c]);
  }
  const RowSpan span = options.shrinkage > 0 ? row_span(X) : RowSpan{};
  const PcaModel global = fit_pca(X, single);
  out.single_pca_fit.resize(n);
  for (int i = 0; i < n; ++i) out.single_pca_fit[i] = projection_error_mm(global, X.row(i));

  const Eigen::MatrixXd Xt = X.transpose();  // one mesh per column
  const Eigen::Index nv = X.cols() / 3;  // a length that is not 3 per vertex threw above (the in-sample fits)
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < n; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j)
      if (j != i) best = std::min(best, vertex_error_mm(Xt.col(i).data(), Xt.col(j).data(), nv));
    out.retrieval[i] = best;
    out.single_pca[i] = folds.error_mm(i, single);
    const int f = fold_of[labels[i]];
    if (members[labels[i]].size() < 2 || (f < 0 && n > kMaxShrunkFoldModels)) {
      out.divide_conquer[i] = std::numeric_limits<double>::quiet_NaN();
      out.divide_components[i] = 0;
    } else if (f >= 0) {
      out.divide_conquer[i] = cluster_folds[f].error_mm(local[i], options, &out.divide_components[i]);
    } else {
      // Shrunk bases are refitted explicitly (the fold's target covariance is the other cars' as well), in
      // the coordinates of the set's span: every centred row lies in it, so the fit and the residual are
      // those of the full coordinates, at (n − 1) columns instead of d.
      std::vector<int> cluster_rest, rest;
      for (int j = 0; j < n; ++j) {
        if (j == i) continue;
        rest.push_back(j);
        if (labels[j] == labels[i]) cluster_rest.push_back(j);
      }
      const PcaModel m = fit_cluster_pca(select_rows(span.coordinates, cluster_rest),
                                         select_rows(span.coordinates, rest), options);
      const Eigen::RowVectorXd r =
          m.reconstruct(m.project(span.coordinates.row(i))) - span.coordinates.row(i);
      out.divide_conquer[i] =
          mean_vertex_error_mm(r * span.basis.transpose(), Eigen::RowVectorXd::Zero(X.cols()));
      out.divide_components[i] = m.size();
    }
  }
  return out;
}

}  // namespace shape
