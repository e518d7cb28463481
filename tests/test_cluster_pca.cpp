// Cluster PCA shrunk toward the set (fit_cluster_pca), its leave-one-out folds, the reclustered
// leave-one-out protocol, and the options record.
#include <random>
#include <vector>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "libshape/cluster/kmeans.h"
#include "libshape/core/error.h"
#include "libshape/pca/cluster_pca.h"
#include "libshape/pca/leave_one_out.h"
#include "libshape/pca/pca_options_json.h"
#include "libshape/pca/reclustered_loo.h"
#include "tests/test_support.h"

namespace {

Eigen::MatrixXd gaussian(int n, int d, double spread, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, spread);
  Eigen::MatrixXd X(n, d);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) X(i, j) = g(rng) / (1 + j % 7);  // unequal variances: distinct eigenvalues
  return X;
}

// Three blobs of "meshes" (d values, 3 per vertex) of 14, 9 and 4 samples, far apart.
Eigen::MatrixXd blobs(int d, unsigned seed) {
  Eigen::MatrixXd X(27, d);
  X.topRows(14) = gaussian(14, d, 0.05, seed).array() + 1.0;
  X.middleRows(14, 9) = gaussian(9, d, 0.05, seed + 1).array() - 1.0;
  X.bottomRows(4) = gaussian(4, d, 0.05, seed + 2);
  return X;
}

double projector_distance(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return (A.transpose() * A - B.transpose() * B).cwiseAbs().maxCoeff();
}

double orthonormality_error(const Eigen::MatrixXd& B) {
  return (B * B.transpose() - Eigen::MatrixXd::Identity(B.rows(), B.rows())).cwiseAbs().maxCoeff();
}

TEST(ClusterPca, ZeroShrinkageIsFitPca) {
  const Eigen::MatrixXd X = gaussian(12, 15, 1.0, 1);
  shape::PcaOptions o;
  o.shrinkage = 0;
  const shape::PcaModel a = shape::fit_cluster_pca(X.topRows(7), X, o);
  const shape::PcaModel b = shape::fit_pca(X.topRows(7), o);
  EXPECT_TRUE(a.components == b.components);
  EXPECT_TRUE(a.variance == b.variance);
  EXPECT_TRUE(a.mean == b.mean);
}

// A cluster with more own directions than slots: its basis is the leading eigenvectors of the shrunk
// covariance, formed densely here (d × d) as the obviously correct reference.
TEST(ClusterPca, LargeClusterMatchesDenseShrunkCovariance) {
  const Eigen::MatrixXd X = gaussian(30, 12, 1.0, 2);
  const Eigen::MatrixXd Xk = X.topRows(16);
  for (double tau : {0.5, 7.0, 40.0}) {
    shape::PcaOptions o;
    o.shrinkage = tau;
    o.max_components = 4;
    o.explained_variance = 1.0;
    const shape::PcaModel m = shape::fit_cluster_pca(Xk, X, o);
    const Eigen::MatrixXd Yk = Xk.rowwise() - Xk.colwise().mean();
    const Eigen::MatrixXd Yg = X.rowwise() - X.colwise().mean();
    const Eigen::MatrixXd S =
        (Yk.transpose() * Yk + tau * Yg.transpose() * Yg / (X.rows() - 1)) / (Xk.rows() - 1 + tau);
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S);
    const Eigen::MatrixXd top = eig.eigenvectors().rightCols(4).rowwise().reverse().transpose();
    ASSERT_EQ(m.size(), 4);
    EXPECT_LT(projector_distance(m.components, top), 1e-9) << tau;
    EXPECT_LT((m.variance - eig.eigenvalues().tail(4).reverse()).cwiseAbs().maxCoeff(), 1e-9) << tau;
    EXPECT_NEAR(m.total_variance, S.trace(), 1e-9);
    EXPECT_LT((m.mean - Xk.colwise().mean()).cwiseAbs().maxCoeff(), 1e-15);  // the mean is not shrunk
    EXPECT_LT(orthonormality_error(m.components), 1e-12);
  }
}

// A cluster of 4 with 10 slots: its own 3 directions first (its members reconstructed exactly), then the
// set's leading directions in their complement, as many as the cap allows, never more than 10.
TEST(ClusterPca, SmallClusterKeepsItsOwnDirectionsAndFillsFromTheSet) {
  const Eigen::MatrixXd X = gaussian(40, 30, 1.0, 3);
  const Eigen::MatrixXd Xk = X.topRows(4);
  shape::PcaOptions o;  // defaults: shrinkage 40, cap 10, explained variance 0.95
  o.explained_variance = 1.0;
  const shape::PcaModel m = shape::fit_cluster_pca(Xk, X, o);
  ASSERT_EQ(m.size(), 10);
  EXPECT_LT(orthonormality_error(m.components), 1e-12);
  EXPECT_LT((m.reconstruct(m.project(Xk)) - Xk).cwiseAbs().maxCoeff(), 1e-12);
  const shape::PcaModel own = shape::fit_pca(Xk, o);
  ASSERT_EQ(own.size(), 3);
  EXPECT_LT(projector_distance(m.components.topRows(3), own.components), 1e-12);
  // The fill: the leading directions of the set's covariance once the cluster's span is projected out.
  const Eigen::MatrixXd P = Eigen::MatrixXd::Identity(30, 30) - own.components.transpose() * own.components;
  const Eigen::MatrixXd Yg = (X.rowwise() - X.colwise().mean()) * P;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Yg.transpose() * Yg);
  const Eigen::MatrixXd fill = eig.eigenvectors().rightCols(7).transpose();
  EXPECT_LT(projector_distance(m.components.bottomRows(7), fill), 1e-9);
  EXPECT_LE(m.variance_ratio.sum(), 1.0 + 1e-12);
  // A lower explained-variance share keeps fewer, a cap keeps at most the cap.
  o.max_components = 5;
  EXPECT_EQ(shape::fit_cluster_pca(Xk, X, o).size(), 5);
}

TEST(ClusterPca, ComponentChoiceIsDeterministicAndCapped) {
  const Eigen::MatrixXd X = gaussian(50, 36, 1.0, 4);
  for (int m : {1, 2, 6, 11, 25})
    for (double tau : {0.0, 1.0, 40.0})
      for (double ev : {0.5, 0.95, 1.0}) {
        shape::PcaOptions o;
        o.shrinkage = tau;
        o.explained_variance = ev;
        const shape::PcaModel a = shape::fit_cluster_pca(X.topRows(m), X, o);
        const shape::PcaModel b = shape::fit_cluster_pca(X.topRows(m), X, o);
        EXPECT_LE(a.size(), 10) << m << " " << tau << " " << ev;
        if (tau == 0) EXPECT_LE(a.size(), std::max(m - 1, 0));
        EXPECT_TRUE(a.components == b.components);  // bit for bit
        EXPECT_TRUE(a.variance == b.variance);
        if (a.size() > 0) EXPECT_LT(orthonormality_error(a.components), 1e-11);
      }
}

// Mirror of a flattened mesh of 8 vertices whose pairs are (0 1) (2 3) ...: swap each pair, negate x.
Eigen::RowVectorXd mirrored(const Eigen::RowVectorXd& v) {
  Eigen::RowVectorXd out(v.size());
  for (int p = 0; p < 8; p += 2)
    for (int c = 0; c < 3; ++c) {
      const double sign = c == 0 ? -1.0 : 1.0;
      out[3 * p + c] = sign * v[3 * (p + 1) + c];
      out[3 * (p + 1) + c] = sign * v[3 * p + c];
    }
  return out;
}

// Every component is a combination of the data's rows, so mirror-symmetric cars give symmetric bases, for a
// large cluster (shrunk eigenvectors) and a small one (own directions, then the set's).
TEST(ClusterPca, SymmetricInputsGiveSymmetricBases) {
  Eigen::MatrixXd X = gaussian(30, 24, 1.0, 8);
  for (Eigen::Index i = 0; i < X.rows(); ++i) X.row(i) = 0.5 * (X.row(i) + mirrored(X.row(i)));
  shape::PcaOptions o;
  o.max_components = 6;
  o.explained_variance = 1.0;
  for (int m : {3, 20}) {
    const shape::PcaModel p = shape::fit_cluster_pca(X.topRows(m), X, o);
    ASSERT_EQ(p.size(), 6) << m;
    EXPECT_LT((p.mean - mirrored(p.mean)).cwiseAbs().maxCoeff(), 1e-12);
    for (int c = 0; c < p.size(); ++c)
      EXPECT_LT((p.components.row(c) - mirrored(p.components.row(c))).cwiseAbs().maxCoeff(), 1e-9) << m;
  }
}

TEST(ClusterPca, BadInput) {
  const Eigen::MatrixXd X = gaussian(10, 9, 1.0, 5);
  shape::PcaOptions o;
  o.shrinkage = -1;
  EXPECT_THROW(shape::fit_cluster_pca(X.topRows(4), X, o), shape::Error);
  o.shrinkage = std::nan("");
  EXPECT_THROW(shape::fit_cluster_pca(X.topRows(4), X, o), shape::Error);
  o.shrinkage = 5;
  EXPECT_THROW(shape::fit_cluster_pca(X.topRows(4), X.leftCols(6), o), shape::Error);
  Eigen::MatrixXd bad = X;
  bad(7, 2) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(shape::fit_cluster_pca(X.topRows(4), bad, o), shape::Error);
  EXPECT_THROW(shape::fit_cluster_pca(X.topRows(0), X, o), shape::Error);
}

// The reference for one shrunk fold: the held-out row's cluster-mates and the other rows of a copy of X
// without the held-out row, so that the row's own values cannot reach the basis.
double fold_reference_mm(const Eigen::MatrixXd& X, const Eigen::VectorXi& labels, int held,
                         const Eigen::RowVectorXd& x, const shape::PcaOptions& o) {
  std::vector<int> mates, rest;
  for (int j = 0; j < X.rows(); ++j) {
    if (j == held) continue;
    rest.push_back(j);
    if (labels[j] == labels[held]) mates.push_back(j);
  }
  const shape::PcaModel m =
      shape::fit_cluster_pca(shape::select_rows(X, mates), shape::select_rows(X, rest), o);
  return shape::mean_vertex_error_mm(x, m.reconstruct(m.project(x)));
}

// With shrinkage the held-out car's own values must reach neither its cluster's basis nor the set's
// covariance that basis borrows: replacing it by a far-off shape changes its score only through its own
// projection, which the reference computes on a basis built without it.
TEST(LeaveOneOut, ShrunkFoldsDoNotSeeTheHeldOutCar) {
  const Eigen::MatrixXd X = blobs(18, 6);
  Eigen::VectorXi labels(27);
  for (int i = 0; i < 27; ++i) labels[i] = i < 14 ? 0 : i < 23 ? 1 : 2;
  shape::PcaOptions o;
  o.shrinkage = 10;
  o.max_components = 6;
  o.explained_variance = 1.0;
  const shape::LooComparison c = shape::leave_one_out_comparison(X, labels, o);
  for (int i : {0, 13, 20, 24}) {
    EXPECT_NEAR(c.divide_conquer[i], fold_reference_mm(X, labels, i, X.row(i), o), 1e-9);
    Eigen::MatrixXd moved = X;
    moved.row(i) = X.row(i) * 3.0 + Eigen::RowVectorXd::LinSpaced(18, 0, 5);
    const shape::LooComparison d = shape::leave_one_out_comparison(moved, labels, o);
    EXPECT_NEAR(d.divide_conquer[i], fold_reference_mm(X, labels, i, moved.row(i), o), 1e-9) << i;
    EXPECT_NE(d.divide_conquer[i], c.divide_conquer[i]);  // the score itself did change
  }
  // Small clusters (4 members, 3 in a fold) get all the slots through the set.
  EXPECT_EQ(c.divide_components[24], 6);
  o.shrinkage = 0;
  EXPECT_EQ(shape::leave_one_out_comparison(X, labels, o).divide_components[24], 2);
}

// The strict protocol: the fold's clustering never sees the held-out car. The reference runs k-means on a
// copy of X without the row; the same score must come out whatever that row holds, as long as its nearest
// centre is the same.
TEST(ReclusteredLoo, HeldOutCarTakesNoPartInClusteringOrBasis) {
  const Eigen::MatrixXd X = blobs(18, 7);
  shape::ClusterOptions co;
  co.k = 3;
  co.kmeans.restarts = 5;
  co.normalization = shape::ShapeNormalization::None;
  shape::PcaOptions o;
  o.max_components = 5;
  const auto reference = [&](const Eigen::MatrixXd& data, int held) {
    std::vector<int> rest;
    for (int j = 0; j < data.rows(); ++j)
      if (j != held) rest.push_back(j);
    const shape::KMeansResult km = shape::kmeans(shape::select_rows(data, rest), co.k, co.kmeans);
    Eigen::Index c = 0;
    (km.centers.rowwise() - data.row(held)).rowwise().squaredNorm().minCoeff(&c);
    std::vector<int> mates;
    for (std::size_t a = 0; a < rest.size(); ++a)
      if (km.labels[static_cast<Eigen::Index>(a)] == c) mates.push_back(rest[a]);
    const shape::PcaModel m =
        shape::fit_cluster_pca(shape::select_rows(data, mates), shape::select_rows(data, rest), o);
    return shape::mean_vertex_error_mm(data.row(held), m.reconstruct(m.project(data.row(held))));
  };
  const shape::ReclusteredLoo r = shape::leave_one_out_reclustered(X, co, o);
  ASSERT_EQ(r.divide_conquer.size(), 27);
  for (int i : {2, 17, 25}) EXPECT_NEAR(r.divide_conquer[i], reference(X, i), 1e-12) << i;
  EXPECT_EQ(r.smallest.minCoeff(), 3);  // the 4-blob minus one, in its own fold; 4 elsewhere
  EXPECT_EQ(r.smallest.maxCoeff(), 4);
  // Move row 2 within its blob's reach: its fold's clustering and basis are the ones built without it.
  Eigen::MatrixXd moved = X;
  moved.row(2) = X.row(2) + 0.3 * (X.row(3) - X.row(2));
  const shape::ReclusteredLoo s = shape::leave_one_out_reclustered(moved, co, o);
  EXPECT_EQ(s.cluster[2], r.cluster[2]);
  EXPECT_NEAR(s.divide_conquer[2], reference(moved, 2), 1e-12);
  const shape::ReclusteredLoo again = shape::leave_one_out_reclustered(X, co, o);
  EXPECT_TRUE(again.divide_conquer == r.divide_conquer);  // deterministic
  co.k = 27;
  EXPECT_THROW(shape::leave_one_out_reclustered(X, co, o), shape::Error);
}

TEST(ClusterPca, OptionsRecord) {
  shape::PcaOptions o{7, 0.5, 12.5};
  const nlohmann::json j = o;
  EXPECT_EQ(j.at("shrinkage").get<double>(), 12.5);
  const auto back = j.get<shape::PcaOptions>();
  EXPECT_EQ(back.max_components, 7);
  EXPECT_EQ(back.explained_variance, 0.5);
  EXPECT_EQ(back.shrinkage, 12.5);
  // A manifest written before the option existed fitted each cluster on its own.
  const auto old =
      nlohmann::json{{"max_components", 10}, {"explained_variance", 0.95}}.get<shape::PcaOptions>();
  EXPECT_EQ(old.shrinkage, 0.0);
  EXPECT_THROW((nlohmann::json{{"explained_variance", 0.95}}.get<shape::PcaOptions>()),
               nlohmann::json::exception);
}

}  // namespace

// Above kMaxShrunkFoldModels cars the shrunk divide-and-conquer folds are left out (n/a), not run for hours;
// without shrinkage the downdate still gives them, and the other columns are there either way.
TEST(LeaveOneOut, ShrunkFoldsAreLeftOutAboveTheSizeLimit) {
  const int n = shape::kMaxShrunkFoldModels + 1;
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd X(n, 12);
  Eigen::VectorXi labels(n);
  for (int i = 0; i < n; ++i) {
    labels[i] = i % 2;
    for (int j = 0; j < X.cols(); ++j) X(i, j) = g(rng) + (labels[i] ? 3.0 : 0.0);
  }
  shape::PcaOptions o;
  o.max_components = 3;
  const shape::LooComparison shrunk = shape::leave_one_out_comparison(X, labels, o);
  EXPECT_TRUE(shrunk.divide_conquer.array().isNaN().all());
  EXPECT_TRUE(shrunk.single_pca.allFinite());
  EXPECT_TRUE(shrunk.divide_conquer_fit.allFinite());
  o.shrinkage = 0;
  EXPECT_TRUE(shape::leave_one_out_comparison(X, labels, o).divide_conquer.allFinite());
  Eigen::MatrixXd Y = X.topRows(n - 2);
  o.shrinkage = 40;
  EXPECT_TRUE(shape::leave_one_out_comparison(Y, labels.head(n - 2), o).divide_conquer.allFinite());
}
