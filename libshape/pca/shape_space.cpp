#include "libshape/pca/shape_space.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "libshape/core/error.h"
#include "libshape/core/json_util.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/npy.h"
#include "libshape/io/write_mesh.h"
#include "libshape/pca/cluster_pca.h"
#include "libshape/pca/pca_options_json.h"

namespace shape {
namespace {

std::vector<double> to_vector(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

// Mean of v over rows, ignoring NaN; NaN when none.
double mean_over(const Eigen::VectorXd& v, const std::vector<int>& rows) {
  double sum = 0;
  int count = 0;
  for (int r : rows)
    if (std::isfinite(v[r])) {
      sum += v[r];
      ++count;
    }
  return count ? sum / count : std::nan("");
}

std::string mm(double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

}  // namespace

ShapeSpace build_shape_space(const MeshSet& set, const Clustering& clustering, const PcaOptions& options) {
  if (clustering.vertices > 0 && clustering.vertices != set.vertices())
    throw Error("clustering: made on meshes of " + std::to_string(clustering.vertices) + " vertices, " +
                set.files.front().string() + " has " + std::to_string(set.vertices()));
  const Eigen::VectorXi labels = cluster_labels(set, clustering, "clustering");
  ShapeSpace s;
  s.F = set.F;
  s.options = options;
  s.names = set.names;
  s.clusters.resize(clustering.clusters.size());
  for (int i = 0; i < set.size(); ++i) s.clusters[labels[i]].rows.push_back(i);
  for (std::size_t k = 0; k < s.clusters.size(); ++k) {
    ShapeCluster& c = s.clusters[k];
    // Members in mesh-set order, so rows[j] is members[j].
    for (int r : c.rows)
      for (const auto& m : clustering.clusters[k])
        if (m.name == set.names[r]) c.members.push_back(m);
    Eigen::MatrixXd Xk(static_cast<Eigen::Index>(c.rows.size()), set.X.cols());
    for (std::size_t j = 0; j < c.rows.size(); ++j)
      Xk.row(static_cast<Eigen::Index>(j)) = set.X.row(c.rows[j]);
    c.pca = fit_cluster_pca(Xk, set.X, options);
    c.coefficients = c.pca.project(Xk);
    const Eigen::MatrixXd R = c.pca.reconstruct(c.coefficients);
    c.residual_mm.resize(Xk.rows());
    for (Eigen::Index j = 0; j < Xk.rows(); ++j) c.residual_mm[j] = mean_vertex_error_mm(Xk.row(j), R.row(j));
  }
  s.loo = leave_one_out_comparison(set.X, labels, options);
  return s;
}

void write_shape_bundle(const std::filesystem::path& dir, const ShapeSpace& space, double output_scale) {
  if (!(output_scale > 0)) throw Error("shape bundle: output scale must be positive");
  nlohmann::json clusters = nlohmann::json::array();
  for (std::size_t k = 0; k < space.clusters.size(); ++k) {
    const ShapeCluster& c = space.clusters[k];
    const std::string mean_file = "merge_mean_car_shape/merge_mean_car_model_" + std::to_string(k) + ".obj";
    const std::string comp_file = "pca_components/new_merge_" + std::to_string(k) + "_components.npy";
    write_obj(dir / mean_file, unflatten_vertices(c.pca.mean * output_scale), space.F);
    const Eigen::Index d = c.pca.components.cols();
    std::vector<double> values(static_cast<std::size_t>(c.pca.components.size()));
    for (Eigen::Index i = 0; i < c.pca.components.rows(); ++i)
      for (Eigen::Index j = 0; j < d; ++j)
        values[static_cast<std::size_t>(i * d + j)] = c.pca.components(i, j);
    write_npy(dir / comp_file,
              make_npy_float64({static_cast<std::size_t>(c.pca.size()), static_cast<std::size_t>(d / 3), 3},
                               std::move(values)));
    nlohmann::json members = nlohmann::json::array();
    for (std::size_t j = 0; j < c.members.size(); ++j) {
      const auto& m = c.members[j];
      nlohmann::json e;
      e["id"] = m.id >= 0 ? nlohmann::json(m.id) : nlohmann::json(nullptr);
      e["name"] = m.name;
      if (!m.model.empty()) e["model"] = m.model;
      e["coefficients"] =
          to_vector(c.coefficients.row(static_cast<Eigen::Index>(j)).transpose() * output_scale);
      e["residual_mm"] = c.residual_mm[static_cast<Eigen::Index>(j)];
      e["loo_error_mm"] = number_or_null(space.loo.divide_conquer[c.rows[j]]);
      e["loo_components"] = space.loo.divide_components[c.rows[j]];
      members.push_back(e);
    }
    const double s2 = output_scale * output_scale;
    clusters.push_back({{"index", k},
                        {"mean", mean_file},
                        {"components", comp_file},
                        {"n_components", c.pca.size()},
                        {"explained_variance", to_vector(c.pca.variance * s2)},
                        {"explained_variance_ratio", to_vector(c.pca.variance_ratio)},
                        {"total_variance", c.pca.total_variance * s2},
                        {"loo_error_mm", number_or_null(mean_over(space.loo.divide_conquer, c.rows))},
                        {"members", members}});
  }
  std::vector<int> all(space.names.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  nlohmann::json j;
  j["format"] = "shapekit shape bundle (GSNet layout)";
  j["scale"] = output_scale;
  j["units"] = output_scale == 1.0 ? "metres, CAD frame" : "CAD frame metres times scale";
  j["vertices"] = space.clusters.empty() ? 0 : space.clusters.front().pca.mean.size() / 3;
  j["blend"] = "V = sum_k p_k * (mean_k + c_k . B_k)";
  j["pca"] = space.options;
  j["clusters"] = clusters;
  j["loo_mm"] = {
      {"retrieval", number_or_null(mean_over(space.loo.retrieval, all))},
      {"single_pca", number_or_null(mean_over(space.loo.single_pca, all))},
      {"single_pca_components", space.loo.single_components},
      {"divide_and_conquer", number_or_null(mean_over(space.loo.divide_conquer, all))},
      {"in_sample_single_pca", number_or_null(mean_over(space.loo.single_pca_fit, all))},
      {"in_sample_divide_and_conquer", number_or_null(mean_over(space.loo.divide_conquer_fit, all))},
      {"units", "millimetres, CAD frame (independent of scale)"}};
  write_text_atomically(dir / "basis.json", j.dump(2) + "\n");
}

std::string loo_table(const ShapeSpace& space) {
  std::ostringstream o;
  o << "| cluster | members | components | retrieval (mm) | single PCA (mm) | divide-and-conquer (mm) "
       "| in-sample single PCA (mm) | in-sample divide-and-conquer (mm) |\n"
    << "|---|---|---|---|---|---|---|---|\n";
  const auto row = [&](const std::vector<int>& rows) {
    return mm(mean_over(space.loo.retrieval, rows)) + " | " + mm(mean_over(space.loo.single_pca, rows)) +
           " | " + mm(mean_over(space.loo.divide_conquer, rows)) + " | " +
           mm(mean_over(space.loo.single_pca_fit, rows)) + " | " +
           mm(mean_over(space.loo.divide_conquer_fit, rows)) + " |\n";
  };
  std::vector<int> all;
  int components = 0;
  for (std::size_t k = 0; k < space.clusters.size(); ++k) {
    const ShapeCluster& c = space.clusters[k];
    all.insert(all.end(), c.rows.begin(), c.rows.end());
    components += c.pca.size();
    o << "| " << k << " | " << c.rows.size() << " | " << c.pca.size() << " | " << row(c.rows);
  }
  o << "| all | " << all.size() << " | " << components << " (single PCA: " << space.loo.single_components
    << ") | " << row(all);
  return o.str();
}

}  // namespace shape
