// fit_pca_top (pca/top_components.h) against a slow obviously-correct reference: the full eigendecomposition
// of the sample covariance.
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Eigenvalues>

#include "libshape/core/error.h"
#include "libshape/pca/pca.h"
#include "libshape/pca/top_components.h"

namespace {

// n rows: `rank` directions of spread 10/(i+1) (distinct, so each component is well defined) plus noise,
// offset from the origin.
Eigen::MatrixXd spread_data(int n, int d, int rank, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd basis(rank, d), coeff(n, rank);
  for (int i = 0; i < rank; ++i)
    for (int j = 0; j < d; ++j) basis(i, j) = g(rng);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < rank; ++k) coeff(i, k) = g(rng) * (10.0 / (k + 1));
  Eigen::MatrixXd X = coeff * basis;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) X(i, j) += 2.0 + noise * g(rng);
  return X;
}

// The reference: every eigenpair of the d × d covariance, by decreasing eigenvalue.
void reference(const Eigen::MatrixXd& X, Eigen::VectorXd& variance, Eigen::MatrixXd& components) {
  const Eigen::MatrixXd Xc = X.rowwise() - X.colwise().mean();
  const Eigen::MatrixXd C = Xc.transpose() * Xc / static_cast<double>(X.rows() - 1);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(C);
  variance = eig.eigenvalues().reverse();
  components = eig.eigenvectors().rowwise().reverse().transpose();
}

void expect_matches_reference(const Eigen::MatrixXd& X, int r, const shape::TopPcaOptions& o) {
  Eigen::VectorXd var;
  Eigen::MatrixXd comp;
  reference(X, var, comp);
  int iterations = -1;
  const shape::PcaModel m = shape::fit_pca_top(X, r, o, &iterations);
  EXPECT_GT(iterations, 0) << "the iteration, not the dense fallback, should have answered";
  ASSERT_EQ(m.size(), r);
  EXPECT_NEAR(m.total_variance, var.sum(), 1e-9 * var.sum());
  const Eigen::MatrixXd coords = m.project(X);
  const Eigen::MatrixXd ref_coords = (X.rowwise() - X.colwise().mean()) * comp.topRows(r).transpose();
  for (int i = 0; i < r; ++i) {
    EXPECT_NEAR(m.variance[i], var[i], 1e-9 * var[0]) << "component " << i;
    EXPECT_NEAR(m.variance_ratio[i], var[i] / var.sum(), 1e-9) << "component " << i;
    // Up to sign: |cos| of the angle to the reference eigenvector.
    EXPECT_NEAR(std::abs(m.components.row(i).dot(comp.row(i))), 1.0, 1e-9) << "component " << i;
    const double sign = m.components.row(i).dot(comp.row(i)) > 0 ? 1 : -1;
    EXPECT_LT((coords.col(i) - sign * ref_coords.col(i)).cwiseAbs().maxCoeff(),
              1e-7 * ref_coords.col(i).cwiseAbs().maxCoeff())
        << "coordinate " << i;
  }
  EXPECT_LT((m.components * m.components.transpose() - Eigen::MatrixXd::Identity(r, r)).cwiseAbs().maxCoeff(),
            1e-12);
}

TEST(TopPca, WideDataMatchesFullEigendecomposition) {
  shape::TopPcaOptions o;
  o.block = 6;  // below min(n, d), so the iteration runs
  expect_matches_reference(spread_data(40, 90, 8, 0.05, 1), 2, o);
}

TEST(TopPca, TallDataMatchesFullEigendecomposition) {
  shape::TopPcaOptions o;
  o.block = 5;
  expect_matches_reference(spread_data(120, 30, 6, 0.1, 2), 3, o);
}

TEST(TopPca, SignConventionAndResultEqualFitPca) {
  const Eigen::MatrixXd X = spread_data(50, 70, 5, 0.02, 3);
  shape::TopPcaOptions o;
  o.block = 6;
  const shape::PcaModel top = shape::fit_pca_top(X, 2, o);
  shape::PcaOptions po;
  po.max_components = 2;
  po.explained_variance = 1.0;
  const shape::PcaModel full = shape::fit_pca(X, po);
  ASSERT_EQ(top.size(), full.size());
  EXPECT_LT((top.components - full.components).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT((top.mean - full.mean).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(TopPca, Deterministic) {
  const Eigen::MatrixXd X = spread_data(60, 80, 10, 0.1, 4);
  shape::TopPcaOptions o;
  o.block = 5;
  const shape::PcaModel a = shape::fit_pca_top(X, 2, o), b = shape::fit_pca_top(X, 2, o);
  EXPECT_TRUE(a.components == b.components);  // bit for bit
  EXPECT_TRUE(a.variance == b.variance);
}

TEST(TopPca, FallsBackToFitPcaWhenNotConverged) {
  const Eigen::MatrixXd X = spread_data(40, 60, 12, 0.5, 5);
  shape::TopPcaOptions o;
  o.block = 3;
  o.max_iterations = 1;
  o.tolerance = 1e-15;
  int iterations = -1;
  const shape::PcaModel m = shape::fit_pca_top(X, 2, o, &iterations);
  EXPECT_EQ(iterations, 0);
  shape::PcaOptions po;
  po.max_components = 2;
  po.explained_variance = 1.0;
  EXPECT_TRUE(m.components == shape::fit_pca(X, po).components);
}

TEST(TopPca, DegenerateData) {
  shape::TopPcaOptions o;
  o.block = 3;
  // One sample, or all samples equal: no component.
  EXPECT_EQ(shape::fit_pca_top(Eigen::MatrixXd::Ones(1, 20), 2, o).size(), 0);
  const shape::PcaModel same = shape::fit_pca_top(Eigen::MatrixXd::Ones(30, 20), 2, o);
  EXPECT_EQ(same.size(), 0);
  EXPECT_EQ(same.total_variance, 0);
  // Samples on a line: one component, along the line.
  Eigen::MatrixXd X(30, 20);
  const Eigen::RowVectorXd dir = Eigen::RowVectorXd::LinSpaced(20, 1, 2).normalized();
  for (int i = 0; i < 30; ++i) X.row(i) = (i - 7.0) * dir;
  const shape::PcaModel line = shape::fit_pca_top(X, 2, o);
  ASSERT_EQ(line.size(), 1);
  EXPECT_NEAR(line.components.row(0).dot(dir), 1.0, 1e-12);
  EXPECT_NEAR(line.variance_ratio[0], 1.0, 1e-12);
}

TEST(TopPca, BadInputThrows) {
  const Eigen::MatrixXd X = spread_data(10, 20, 3, 0.1, 6);
  shape::TopPcaOptions o;
  EXPECT_THROW(shape::fit_pca_top(Eigen::MatrixXd(0, 4), 2, o), shape::Error);
  Eigen::MatrixXd bad = X;
  bad(3, 4) = std::nan("");
  EXPECT_THROW(shape::fit_pca_top(bad, 2, o), shape::Error);
  EXPECT_THROW(shape::fit_pca_top(X, -1, o), shape::Error);
  o.block = 1;
  EXPECT_THROW(shape::fit_pca_top(X, 2, o), shape::Error);
  o = {};
  o.tolerance = 0;
  EXPECT_THROW(shape::fit_pca_top(X, 2, o), shape::Error);
  o = {};
  o.max_iterations = 0;
  EXPECT_THROW(shape::fit_pca_top(X, 2, o), shape::Error);
}

}  // namespace
