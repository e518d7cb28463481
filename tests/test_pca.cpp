// PCA, the leave-one-out comparison, the shape bundle (GSNet layout) and `shapekit pca`.
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "libshape/cluster/clustering.h"
#include "libshape/core/error.h"
#include "libshape/io/npy.h"
#include "libshape/io/read_mesh.h"
#include "libshape/pca/leave_one_out.h"
#include "libshape/pca/pca.h"
#include "libshape/pca/shape_space.h"
#include "tests/test_support.h"

namespace {

using shape::test::TempDir;

// n samples on a `rank`-dimensional affine subspace of R^d with decreasing spread, plus `noise`.
Eigen::MatrixXd low_rank(int n, int d, int rank, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd basis(rank, d), coeff(n, rank), X(n, d);
  for (int i = 0; i < rank; ++i)
    for (int j = 0; j < d; ++j) basis(i, j) = g(rng);
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < rank; ++r) coeff(i, r) = g(rng) * (10.0 / (r + 1));
  X = coeff * basis;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) X(i, j) += 3.0 + noise * g(rng);
  return X;
}

double orthonormality_error(const Eigen::MatrixXd& B) {
  return (B * B.transpose() - Eigen::MatrixXd::Identity(B.rows(), B.rows())).cwiseAbs().maxCoeff();
}

TEST(Pca, RecoversLowRankDataExactly) {
  const Eigen::MatrixXd X = low_rank(20, 30, 4, 0.0, 1);
  shape::PcaOptions o;
  o.explained_variance = 1.0;
  const shape::PcaModel m = shape::fit_pca(X, o);
  EXPECT_EQ(m.size(), 4);  // no zero-variance directions beyond the rank
  EXPECT_LT(orthonormality_error(m.components), 1e-12);
  EXPECT_LT((m.reconstruct(m.project(X)) - X).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_NEAR(m.variance_ratio.sum(), 1.0, 1e-12);
  EXPECT_TRUE(
      std::is_sorted(m.variance.data(), m.variance.data() + m.variance.size(), std::greater<double>()));
  EXPECT_LT((m.mean - X.colwise().mean()).norm(), 1e-12);
}

TEST(Pca, ComponentRuleAndCaps) {
  const Eigen::MatrixXd X = low_rank(30, 40, 12, 0.01, 2);
  shape::PcaOptions o;
  o.explained_variance = 0.6;
  const shape::PcaModel m = shape::fit_pca(X, o);
  ASSERT_GE(m.size(), 1);
  EXPECT_GE(m.variance_ratio.sum(), 0.6);
  EXPECT_LT(m.variance_ratio.head(m.size() - 1).sum(), 0.6);  // the fewest that reach it
  o.explained_variance = 1.0;
  EXPECT_EQ(shape::fit_pca(X, o).size(), 10);            // max_components
  EXPECT_EQ(shape::fit_pca(X.topRows(5), o).size(), 4);  // members − 1
  EXPECT_EQ(shape::fit_pca(X.topRows(1), o).size(), 0);
  o.explained_variance = 0;
  EXPECT_THROW(shape::fit_pca(X, o), shape::Error);
  o.explained_variance = 0.9;
  Eigen::MatrixXd bad = X;
  bad(3, 3) = std::nan("");
  EXPECT_THROW(shape::fit_pca(bad, o), shape::Error);
}

TEST(LeaveOneOut, SeparateSubspacesFavourDivideAndConquer) {
  // Two clusters on different 3-D subspaces, 3 mesh "vertices" (9 values) of noise-free data each: each
  // cluster's basis (≤ 3 components) represents its held-out members exactly, the global basis with the
  // same 6 components cannot span both affine subspaces plus their offset in general.
  Eigen::MatrixXd X(24, 9);
  X.topRows(12) = low_rank(12, 9, 3, 0.0, 4);
  X.bottomRows(12) = low_rank(12, 9, 3, 0.0, 5).array() + 40.0;
  Eigen::VectorXi labels(24);
  labels << Eigen::VectorXi::Zero(12), Eigen::VectorXi::Ones(12);
  shape::PcaOptions o;
  o.explained_variance = 1.0;
  o.shrinkage = 0;  // each cluster on its own (test_cluster_pca.cpp has the shrunk folds)
  const shape::LooComparison c = shape::leave_one_out_comparison(X, labels, o);
  EXPECT_EQ(c.single_components, 6);
  EXPECT_LT(c.divide_conquer.maxCoeff(), 1e-6);
  EXPECT_GT(c.single_pca.mean(), 1.0);
  // Retrieval is the closest other row under the same measure.
  double best = 1e300;
  for (int j = 1; j < 24; ++j) best = std::min(best, shape::mean_vertex_error_mm(X.row(0), X.row(j)));
  EXPECT_DOUBLE_EQ(c.retrieval[0], best);
  EXPECT_THROW(shape::leave_one_out_comparison(X, labels.head(5), o), shape::Error);
}

// The folds are computed through the Gram matrix; they must equal refitting fit_pca without the car.
TEST(LeaveOneOut, EqualsExplicitRefit) {
  const Eigen::MatrixXd X = low_rank(14, 12, 6, 0.3, 8);
  Eigen::VectorXi labels(14);
  labels << 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1;
  shape::PcaOptions o;
  o.explained_variance = 0.8;
  o.max_components = 4;
  o.shrinkage = 0;  // the downdated folds
  const shape::LooComparison c = shape::leave_one_out_comparison(X, labels, o);
  for (int i = 0; i < 14; ++i) {
    std::vector<int> rows;
    for (int j = 0; j < 14; ++j)
      if (j != i && labels[j] == labels[i]) rows.push_back(j);
    Eigen::MatrixXd T(static_cast<Eigen::Index>(rows.size()), X.cols());
    for (std::size_t j = 0; j < rows.size(); ++j) T.row(static_cast<Eigen::Index>(j)) = X.row(rows[j]);
    const shape::PcaModel m = shape::fit_pca(T, o);
    EXPECT_EQ(c.divide_components[i], m.size());
    EXPECT_NEAR(c.divide_conquer[i],
                shape::mean_vertex_error_mm(X.row(i), m.reconstruct(m.project(X.row(i)))), 1e-8);
    EXPECT_GT(c.divide_conquer[i], 0.0);
  }
}

// Slow, obviously correct reference for one fold: fit_pca on the other rows of the group, then project.
double refit_error_mm(const Eigen::MatrixXd& X, const std::vector<int>& group, int held,
                      const shape::PcaOptions& o, int* components) {
  std::vector<int> rows;
  for (int j : group)
    if (j != held) rows.push_back(j);
  Eigen::MatrixXd T(static_cast<Eigen::Index>(rows.size()), X.cols());
  for (std::size_t j = 0; j < rows.size(); ++j) T.row(static_cast<Eigen::Index>(j)) = X.row(rows[j]);
  const shape::PcaModel m = shape::fit_pca(T, o);
  *components = m.size();
  return shape::mean_vertex_error_mm(X.row(held), m.reconstruct(m.project(X.row(held))));
}

// The downdated folds (single PCA and per cluster) against refitting: random full-rank data, low-rank data
// with noise, and repeated rows (the "many models" benchmark's construction), with a cluster of one.
TEST(LeaveOneOut, DowndateEqualsRefitOnRandomAndRepeatedData) {
  std::vector<Eigen::MatrixXd> sets;
  sets.push_back(low_rank(31, 45, 45, 0.0, 11));  // full rank: every direction has variance
  sets.push_back(low_rank(37, 24, 5, 0.05, 12));
  Eigen::MatrixXd rep(40, 18);
  const Eigen::MatrixXd base = low_rank(13, 18, 6, 0.1, 13);
  for (int i = 0; i < 40; ++i) rep.row(i) = base.row(i % 13);
  sets.push_back(rep);
  for (const Eigen::MatrixXd& X : sets) {
    const int n = static_cast<int>(X.rows());
    // 1e-9 relative, or rounding (1e-12 of the data's scale, in mm) for a row its fold represents exactly.
    const double floor = 1e-12 * 1000.0 * X.cwiseAbs().maxCoeff();
    Eigen::VectorXi labels(n);
    for (int i = 0; i < n; ++i) labels[i] = i == n - 1 ? 2 : i % 2;  // cluster 2 has one member
    for (double ev : {0.7, 0.95, 1.0}) {
      shape::PcaOptions o;
      o.explained_variance = ev;
      o.max_components = 6;
      o.shrinkage = 0;  // the downdated folds
      const shape::LooComparison c = shape::leave_one_out_comparison(X, labels, o);
      shape::PcaOptions single = o;
      single.max_components = c.single_components;
      single.explained_variance = 1.0;
      std::vector<int> everyone(n), group;
      for (int i = 0; i < n; ++i) everyone[i] = i;
      for (int i = 0; i < n; ++i) {
        int r = 0;
        const double s = refit_error_mm(X, everyone, i, single, &r);
        EXPECT_NEAR(c.single_pca[i], s, std::max(1e-9 * s, floor)) << "row " << i << " ev " << ev;
        group.clear();
        for (int j = 0; j < n; ++j)
          if (labels[j] == labels[i]) group.push_back(j);
        if (group.size() < 2) {
          EXPECT_TRUE(std::isnan(c.divide_conquer[i]));
          EXPECT_EQ(c.divide_components[i], 0);
          continue;
        }
        const double d = refit_error_mm(X, group, i, o, &r);
        EXPECT_EQ(c.divide_components[i], r) << "row " << i << " ev " << ev;
        EXPECT_NEAR(c.divide_conquer[i], d, std::max(1e-9 * d, floor)) << "row " << i << " ev " << ev;
      }
      const shape::LooComparison again = shape::leave_one_out_comparison(X, labels, o);
      EXPECT_TRUE(again.single_pca == c.single_pca);  // deterministic, threads or not
      EXPECT_TRUE(again.divide_components == c.divide_components);
    }
  }
}

TEST(LeaveOneOut, MeanVertexErrorInMillimetres) {
  Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(6), b(6);
  b << 0.003, 0.004, 0, 0, 0, 0.001;  // vertex 0 moved 5 mm, vertex 1 moved 1 mm
  EXPECT_NEAR(shape::mean_vertex_error_mm(a, b), 3.0, 1e-12);
  EXPECT_THROW(shape::mean_vertex_error_mm(a, b.head(3)), shape::Error);
}

// Everything below runs on GSNet's 79 released meshes.
class GsnetBundle : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!std::filesystem::exists(shape::test::gsnet_dir() / "car_deform_result" / "0.obj")) return;
    set_ = new shape::MeshSet(shape::load_mesh_set(shape::test::gsnet_dir() / "car_deform_result", 0.35));
    shape::ClusterOptions o;
    o.kmeans.restarts = 20;
    clustering_ = new shape::Clustering(shape::cluster_mesh_set(*set_, o));
    space_ = new shape::ShapeSpace(shape::build_shape_space(*set_, *clustering_));
    dir_ = new TempDir("shapekit-bundle");
    shape::write_shape_bundle(dir_->path() / "m", *space_, 1.0);
    shape::write_shape_bundle(dir_->path() / "gsnet", *space_, 0.35);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete space_;
    delete clustering_;
    delete set_;
  }
  void SetUp() override {
    SHAPEKIT_REQUIRE_SHARED();
    if (!set_) GTEST_SKIP() << "GSNet's release not found under " << shape::test::gsnet_dir();
  }
  static nlohmann::json basis(const std::string& which) {
    std::ifstream in(dir_->path() / which / "basis.json");
    return nlohmann::json::parse(in);
  }
  static shape::MeshSet* set_;
  static shape::Clustering* clustering_;
  static shape::ShapeSpace* space_;
  static TempDir* dir_;
};
shape::MeshSet* GsnetBundle::set_ = nullptr;
shape::Clustering* GsnetBundle::clustering_ = nullptr;
shape::ShapeSpace* GsnetBundle::space_ = nullptr;
TempDir* GsnetBundle::dir_ = nullptr;

TEST_F(GsnetBundle, NpyBasesAreOrthonormalAndAtMostTenRows) {
  const nlohmann::json j = basis("m");
  ASSERT_EQ(j["clusters"].size(), 4u);
  for (int k = 0; k < 4; ++k) {
    for (const char* which : {"m", "gsnet"}) {
      const shape::NpyArray a = shape::read_npy(dir_->path() / which / "pca_components" /
                                                ("new_merge_" + std::to_string(k) + "_components.npy"));
      ASSERT_EQ(a.dtype, shape::NpyArray::DType::Float64);
      ASSERT_EQ(a.shape.size(), 3u);
      EXPECT_EQ(a.shape[1], 1352u);
      EXPECT_EQ(a.shape[2], 3u);
      const std::size_t members = j["clusters"][k]["members"].size();
      EXPECT_LE(a.shape[0], 10u);
      EXPECT_LE(a.shape[0], members - 1);
      EXPECT_GE(a.shape[0], 1u);
      EXPECT_EQ(a.shape[0], j["clusters"][k]["n_components"].get<std::size_t>());
      const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> B(
          a.values.data(), static_cast<Eigen::Index>(a.shape[0]), 4056);
      EXPECT_LT(orthonormality_error(B), 1e-9);
    }
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    shape::read_obj(
        dir_->path() / "m" / "merge_mean_car_shape" / ("merge_mean_car_model_" + std::to_string(k) + ".obj"),
        V, F);
    EXPECT_EQ(V.rows(), 1352);
    EXPECT_EQ(F, set_->F);
  }
}

// V = sum_k p_k (mean_k + c_k B_k) with p one-hot on a member's cluster and its own coefficients, built from
// the files alone, reproduces the member to within its PCA residual, in metres and in GSNet's scale.
TEST_F(GsnetBundle, OneHotBlendReproducesMembers) {
  for (const auto& [which, scale] : {std::pair<std::string, double>{"m", 1.0}, {"gsnet", 0.35}}) {
    const nlohmann::json j = basis(which);
    EXPECT_DOUBLE_EQ(j["scale"].get<double>(), scale);
    for (int k = 0; k < 4; ++k) {
      const auto& c = j["clusters"][k];
      Eigen::MatrixXd mean;
      Eigen::MatrixXi F;
      shape::read_obj(dir_->path() / which / c["mean"].get<std::string>(), mean, F);
      const shape::NpyArray a = shape::read_npy(dir_->path() / which / c["components"].get<std::string>());
      const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> B(
          a.values.data(), static_cast<Eigen::Index>(a.shape[0]), 4056);
      for (const auto& m : c["members"]) {
        const std::vector<double> coeff = m["coefficients"];
        ASSERT_EQ(coeff.size(), a.shape[0]);
        Eigen::RowVectorXd blend = shape::flatten_vertices(mean);
        blend +=
            Eigen::Map<const Eigen::RowVectorXd>(coeff.data(), static_cast<Eigen::Index>(coeff.size())) * B;
        const int row =
            static_cast<int>(std::find(set_->names.begin(), set_->names.end(), m["name"].get<std::string>()) -
                             set_->names.begin());
        ASSERT_LT(row, set_->size());
        const double err = shape::mean_vertex_error_mm(blend / scale, set_->X.row(row));
        EXPECT_NEAR(err, m["residual_mm"].get<double>(), 1e-6) << which << " " << m["name"];
        EXPECT_GT(err, 0.0);
      }
    }
  }
}

TEST_F(GsnetBundle, LooComparisonIsRecorded) {
  const nlohmann::json j = basis("m");
  const auto& loo = j["loo_mm"];
  for (const char* key : {"retrieval", "single_pca", "divide_and_conquer"}) {
    ASSERT_TRUE(loo[key].is_number()) << key;
    EXPECT_GT(loo[key].get<double>(), 1.0);  // millimetres, cars differ by centimetres
    EXPECT_LT(loo[key].get<double>(), 500.0);
  }
  int total = 0;
  for (const auto& c : j["clusters"]) total += c["n_components"].get<int>();
  EXPECT_EQ(loo["single_pca_components"].get<int>(), total);
  // A basis fitted without a car cannot represent it better than the basis fitted with it.
  for (const auto& c : space_->clusters)
    for (std::size_t m = 0; m < c.rows.size(); ++m)
      EXPECT_GE(space_->loo.divide_conquer[c.rows[m]], c.residual_mm[static_cast<Eigen::Index>(m)] - 1e-9);
  EXPECT_NE(shape::loo_table(*space_).find("| all | 79 |"), std::string::npos);
}

TEST(PcaCli, RefusesClustersThatDoNotMatchTheMeshes) {
  SHAPEKIT_REQUIRE_SHARED();
  TempDir dir;
  shape::Clustering c;
  c.k = 1;
  c.clusters = {{{"0", 0, "", 0.0}, {"no-such-car", -1, "", 0.0}}};
  c.input_scale = 0.35;
  shape::write_clusters_json(dir / "clusters.json", c);
  const auto r = shape::test::run_cli(
      "pca --meshes '" + (shape::test::gsnet_dir() / "car_deform_result").string() + "' --clusters '" +
      (dir / "clusters.json").string() + "' --out '" + (dir / "bundle").string() + "'");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("'no-such-car' has no mesh"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "bundle" / "basis.json"));
}

}  // namespace
