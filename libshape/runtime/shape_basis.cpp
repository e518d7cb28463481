#include "libshape/runtime/shape_basis.h"

#include <cmath>
#include <fstream>
#include <new>
#include <regex>
#include <sstream>
#include <string>

#include "libshape/core/car_keypoints.h"
#include "libshape/core/error.h"
#include "libshape/io/annotations.h"
#include "libshape/io/npy.h"
#include "libshape/io/read_mesh.h"
#include "libshape/landmarks/keypoint_semantics.h"
#include "libshape/landmarks/landmarks_record.h"
#include "libshape/template/mirror_record.h"

namespace shape {

namespace {

namespace fs = std::filesystem;

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

std::string number_text(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

fs::path mean_path(const fs::path& dir, int k) {
  return dir / "merge_mean_car_shape" / ("merge_mean_car_model_" + std::to_string(k) + ".obj");
}
fs::path basis_path(const fs::path& dir, int k) {
  return dir / "pca_components" / ("new_merge_" + std::to_string(k) + "_components.npy");
}

// Runs `read` on `file` so that whatever it throws names the file: a shape::Error that does not already
// (an element's own message), an allocation failure (a corrupt size), or any other library exception.
template <typename F>
auto in_file(const fs::path& file, F&& read) -> decltype(read()) {
  try {
    return read();
  } catch (const Error& e) {
    const std::string what = e.what();
    if (what.find(file.string()) != std::string::npos) throw;
    throw Error(quoted(file) + ": " + what);
  } catch (const std::bad_alloc&) {
    throw Error(quoted(file) + ": too large to load (a corrupt size?)");
  } catch (const std::exception& e) {
    throw Error(quoted(file) + ": unreadable (" + std::string(e.what()) + ")");
  }
}

// Rows of a (r, n, 3) C-order array as r × 3n, multiplied by `scale`.
RowMatrixXd rows_of(const NpyArray& a, double scale) {
  const Eigen::Index r = static_cast<Eigen::Index>(a.shape[0]);
  const Eigen::Index cols = static_cast<Eigen::Index>(a.shape[1] * a.shape[2]);
  RowMatrixXd M(r, cols);
  for (Eigen::Index i = 0; i < r * cols; ++i) M.data()[i] = a.values[static_cast<std::size_t>(i)] * scale;
  return M;
}

// Clusters are numbered 0, 1, ... without gaps; a mean or basis file numbered past the first missing pair
// (new_merge_7 beside clusters 0-3) belongs to no cluster the loader reads, so it is an error, not ignored.
void check_no_stray_clusters(const fs::path& dir, int clusters) {
  const std::pair<const char*, std::regex> kinds[] = {
      {"merge_mean_car_shape", std::regex("merge_mean_car_model_([0-9]+)\\.obj")},
      {"pca_components", std::regex("new_merge_([0-9]+)_components\\.npy")}};
  for (const auto& [sub, pattern] : kinds) {
    std::error_code ec;
    for (auto it = fs::directory_iterator(dir / sub, ec); !ec && it != fs::directory_iterator();
         it.increment(ec)) {
      std::smatch m;
      const std::string name = it->path().filename().string();
      if (!std::regex_match(name, m, pattern)) continue;
      const std::string k = m[1].str();
      if (k.size() > 6 || std::stoi(k) >= clusters)
        throw Error(quoted(it->path()) + ": belongs to cluster " + k + ", but the bundle's clusters end at " +
                    std::to_string(clusters - 1) + " (cluster " + std::to_string(clusters) +
                    " has neither mean shape nor basis)");
    }
  }
}

}  // namespace

ShapeBasis ShapeBasis::load(const fs::path& dir, const ShapeBasisOptions& options) {
  if (!(std::isfinite(options.scale) && options.scale > 0))
    throw Error("shape bundle " + quoted(dir) + ": scale must be positive and finite, got " +
                std::to_string(options.scale));
  if (!fs::is_directory(dir)) throw Error("shape bundle " + quoted(dir) + ": not a folder");
  if (!fs::exists(mean_path(dir, 0)))
    throw Error(quoted(mean_path(dir, 0)) + ": missing (no cluster mean shape 0)");

  ShapeBasis b;
  b.scale_ = options.scale;
  std::vector<Eigen::MatrixXd> means;
  std::vector<RowMatrixXd> bases;
  for (int k = 0; fs::exists(mean_path(dir, k)) || fs::exists(basis_path(dir, k)); ++k) {
    const fs::path mp = mean_path(dir, k), bp = basis_path(dir, k);
    if (!fs::exists(mp)) throw Error(quoted(mp) + ": missing, but its basis " + quoted(bp) + " exists");
    if (!fs::exists(bp)) throw Error(quoted(bp) + ": missing, but its mean shape " + quoted(mp) + " exists");
    Eigen::MatrixXd V;
    Eigen::MatrixXi F;
    in_file(mp, [&] { read_obj(mp, V, F); });
    if (k == 0) {
      b.num_vertices_ = static_cast<int>(V.rows());
      b.F_ = F;
    } else if (V.rows() != b.num_vertices_) {
      throw Error(quoted(mp) + ": " + std::to_string(V.rows()) + " vertices, but " +
                  quoted(mean_path(dir, 0)) + " has " + std::to_string(b.num_vertices_));
    } else if (F != b.F_) {
      throw Error(quoted(mp) + ": its faces differ from those of " + quoted(mean_path(dir, 0)));
    }
    const NpyArray a = in_file(bp, [&] { return read_npy(bp); });
    if (a.dtype == NpyArray::DType::Unicode)
      throw Error(quoted(bp) + ": a basis must be numeric, not strings");
    if (a.shape.size() != 3 || a.shape[2] != 3)
      throw Error(quoted(bp) + ": a basis must have shape (n_k, vertices, 3)");
    if (a.shape[1] != static_cast<std::size_t>(b.num_vertices_))
      throw Error(quoted(bp) + ": " + std::to_string(a.shape[1]) + " vertices, but the mean shapes have " +
                  std::to_string(b.num_vertices_));
    // A cluster with a single member has a basis of zero rows: it is represented by its mean alone, and its
    // term in the blend is p_k · mean_k, GSNet's formula with an empty c_k.
    for (double x : a.values)
      if (!std::isfinite(x)) throw Error(quoted(bp) + ": non-finite value in the basis");
    RowMatrixXd B = rows_of(a, 1.0);
    const double err =
        B.rows() == 0
            ? 0.0
            : (B * B.transpose() - Eigen::MatrixXd::Identity(B.rows(), B.rows())).cwiseAbs().maxCoeff();
    if (err > 1e-8)
      throw Error(quoted(bp) + ": basis rows are not orthonormal (max |B·Bᵀ − I| = " + std::to_string(err) +
                  ")");
    means.push_back(V * options.scale);
    bases.push_back(B * options.scale);
    b.offsets_.push_back(b.num_components_);
    b.components_.push_back(static_cast<int>(B.rows()));
    b.num_components_ += static_cast<int>(B.rows());
  }

  check_no_stray_clusters(dir, b.num_clusters());

  const int K = b.num_clusters(), n3 = 3 * b.num_vertices_;
  b.S_.resize(K + b.num_components_, n3);
  for (int k = 0; k < K; ++k) {
    const RowMatrixXd Vk = means[k];  // row-major n×3 is the vertex-major row
    b.S_.row(k) = Eigen::Map<const Eigen::RowVectorXd>(Vk.data(), n3);
    b.S_.middleRows(K + b.offsets_[k], b.components_[k]) = bases[k];
  }

  const fs::path kp = dir / "kpts_mapping" / "kpts_mapping.npy";
  if (!fs::exists(kp)) throw Error(quoted(kp) + ": missing (the landmark table)");
  const NpyArray m = in_file(kp, [&] { return read_npy(kp); });
  if (m.shape.size() != 3 || m.shape[0] != static_cast<std::size_t>(kNumCarKeypoints) || m.shape[1] == 0 ||
      m.shape[2] != 2)
    throw Error(quoted(kp) + ": the landmark table must have shape (" + std::to_string(kNumCarKeypoints) +
                ", T, 2)");
  b.landmarks_.resize(kNumCarKeypoints);
  for (int j = 0; j < kNumCarKeypoints; ++j) {
    const double id = in_file(kp, [&] { return m.number(static_cast<std::size_t>(j) * m.shape[1] * 2); });
    if (!(id >= 0 && id < b.num_vertices_ && id == std::floor(id)))
      throw Error(quoted(kp) + ": keypoint " + std::to_string(j) + " names vertex " + number_text(id) +
                  ", outside 0.." + std::to_string(b.num_vertices_ - 1));
    b.landmarks_(j) = static_cast<int>(id);
  }
  b.landmark_kind_ = options.landmarks;
  if (options.landmarks == LandmarkKind::SurfacePoint) {
    const fs::path sp = dir / "kpts_mapping" / "surface_points.json";
    if (!fs::exists(sp)) throw Error(quoted(sp) + ": missing (surface-point landmarks were asked for)");
    const SurfacePointsRecord r = in_file(sp, [&] {
      std::ifstream in(sp);
      return nlohmann::json::parse(in).get<SurfacePointsRecord>();
    });
    if (r.vertex_count != b.num_vertices_ || r.face_count != b.F_.rows() ||
        r.points.size() != static_cast<size_t>(kNumCarKeypoints) ||
        r.landmark_vertices.size() != static_cast<size_t>(kNumCarKeypoints))
      throw Error(quoted(sp) + ": made for " + std::to_string(r.vertex_count) + " vertices, " +
                  std::to_string(r.face_count) + " faces, " + std::to_string(r.points.size()) +
                  " points; the bundle has " + std::to_string(b.num_vertices_) + ", " +
                  std::to_string(b.F_.rows()) + ", " + std::to_string(kNumCarKeypoints));
    for (int j = 0; j < kNumCarKeypoints; ++j) {
      const SurfacePoint& p = r.points[j];
      if (r.landmark_vertices[j] != b.landmarks_(j))
        throw Error(quoted(sp) + ": keypoint " + std::to_string(j) + " was refined from vertex " +
                    std::to_string(r.landmark_vertices[j]) + ", kpts_mapping.npy's landmark is " +
                    std::to_string(b.landmarks_(j)));
      if (p.face < 0 || p.face >= b.F_.rows() || p.vertices[0] != b.F_(p.face, 0) ||
          p.vertices[1] != b.F_(p.face, 1) || p.vertices[2] != b.F_(p.face, 2))
        throw Error(quoted(sp) + ": keypoint " + std::to_string(j) +
                    "'s point is not on a face of the bundle");
    }
    b.L_ = in_file(sp, [&] { return surface_landmark_map(r.points, b.num_vertices_); });
    b.surface_points_ = r.points;
  } else {
    b.L_ = vertex_landmark_map(std::vector<int>(b.landmarks_.data(), b.landmarks_.data() + kNumCarKeypoints),
                               b.num_vertices_);
  }
  b.S_landmarks_ = RowMatrixXd::Zero(b.S_.rows(), 3 * kNumCarKeypoints);
  for (int j = 0; j < kNumCarKeypoints; ++j)
    for (LandmarkMap::InnerIterator it(b.L_, j); it; ++it)
      b.S_landmarks_.middleCols(3 * j, 3) += it.value() * b.S_.middleCols(3 * it.col(), 3);

  const fs::path kj = dir / "keypoints.json";
  if (fs::exists(kj)) {
    const KeypointRecord r = read_keypoint_record(kj);
    for (int j = 0; j < kNumCarKeypoints; ++j)
      if (r.landmarks[j] != b.landmarks_(j))
        throw Error(quoted(kj) + ": keypoint " + std::to_string(j) + "'s landmark " +
                    std::to_string(r.landmarks[j]) + " differs from kpts_mapping.npy's " +
                    std::to_string(b.landmarks_(j)));
    b.keypoint_names_ = r.names;
    b.flip_pairs_ = r.flip_pairs;
    b.confidence_ = Eigen::Map<const Eigen::VectorXd>(r.confidence.data(), kNumCarKeypoints);
  } else {
    b.keypoint_names_ = apollocar3d_keypoint_names();
  }
  if (fs::exists(dir / "mirror.npy")) b.mirror_ = read_mirror_npy(dir / "mirror.npy", b.num_vertices_);

  const fs::path wp = dir / "wheels.json";
  if (fs::exists(wp)) {
    b.wheels_ = in_file(wp, [&] { return read_wheel_regions(wp, b.num_vertices_); });
  } else {
    Eigen::MatrixXd reference = Eigen::MatrixXd::Zero(b.num_vertices_, 3);
    for (const auto& M : means) reference += M / K;
    b.wheels_ = derive_wheel_regions(reference, b.landmarks_);
  }
  return b;
}

void ShapeBasis::check_inputs(const Eigen::Ref<const RowMatrixXd>& probs,
                              const Eigen::Ref<const RowMatrixXd>& coeffs) const {
  if (probs.cols() != num_clusters() || coeffs.cols() != num_components_ || probs.rows() != coeffs.rows())
    throw Error("blend: expected probabilities N×" + std::to_string(num_clusters()) + " and coefficients N×" +
                std::to_string(num_components_) + ", got " + std::to_string(probs.rows()) + "×" +
                std::to_string(probs.cols()) + " and " + std::to_string(coeffs.rows()) + "×" +
                std::to_string(coeffs.cols()));
  if (!probs.allFinite() || !coeffs.allFinite()) throw Error("blend: non-finite probability or coefficient");
}

void ShapeBasis::blend_batch(const Eigen::Ref<const RowMatrixXd>& probs,
                             const Eigen::Ref<const RowMatrixXd>& coeffs, Eigen::Ref<RowMatrixXd> out) const {
  check_inputs(probs, coeffs);
  if (out.rows() != probs.rows() || out.cols() != S_.cols())
    throw Error("blend: output must be " + std::to_string(probs.rows()) + "×" + std::to_string(S_.cols()));
  // [p | p_k · c_k] times the stacked [means; bases], one GEMV per car: as fast as one GEMM for a 32-deep
  // product, bit-identical for a car alone or in a batch, and single-threaded on purpose: Eigen's OpenMP GEMM
  // was slower than one thread (docs/runtime.md, "Benchmark"), and batch parallelism is the caller's.
  const RowMatrixXd A = blend_coefficients(probs, coeffs);
  for (Eigen::Index i = 0; i < A.rows(); ++i) out.row(i).noalias() = A.row(i) * S_;
}

RowMatrixXd ShapeBasis::blend_coefficients(const Eigen::Ref<const RowMatrixXd>& probs,
                                           const Eigen::Ref<const RowMatrixXd>& coeffs) const {
  const int K = num_clusters();
  RowMatrixXd A(probs.rows(), K + num_components_);
  A.leftCols(K) = probs;
  for (int k = 0; k < K; ++k)
    A.middleCols(K + offsets_[k], components_[k]) =
        coeffs.middleCols(offsets_[k], components_[k]).array().colwise() * probs.col(k).array();
  return A;
}

void ShapeBasis::blend_landmarks_batch(const Eigen::Ref<const RowMatrixXd>& probs,
                                       const Eigen::Ref<const RowMatrixXd>& coeffs,
                                       Eigen::Ref<RowMatrixXd> out) const {
  check_inputs(probs, coeffs);
  if (out.rows() != probs.rows() || out.cols() != S_landmarks_.cols())
    throw Error("blend landmarks: output must be " + std::to_string(probs.rows()) + "×198");
  const RowMatrixXd A = blend_coefficients(probs, coeffs);
  for (Eigen::Index i = 0; i < A.rows(); ++i) out.row(i).noalias() = A.row(i) * S_landmarks_;
}

void ShapeBasis::backward_of(const RowMatrixXd& S, const Eigen::Ref<const RowMatrixXd>& probs,
                             const Eigen::Ref<const RowMatrixXd>& coeffs,
                             const Eigen::Ref<const RowMatrixXd>& grad, Eigen::Ref<RowMatrixXd> d_probs,
                             Eigen::Ref<RowMatrixXd> d_coeffs) const {
  check_inputs(probs, coeffs);
  const Eigen::Index N = probs.rows();
  if (grad.rows() != N || grad.cols() != S.cols() || d_probs.rows() != N || d_probs.cols() != probs.cols() ||
      d_coeffs.rows() != N || d_coeffs.cols() != coeffs.cols())
    throw Error("blend backward: expected the gradient " + std::to_string(N) + "×" +
                std::to_string(S.cols()) + " and outputs of the inputs' sizes, got the gradient " +
                std::to_string(grad.rows()) + "×" + std::to_string(grad.cols()));
  // Jᵀ·g through H = g·Sᵀ, the gradient with respect to the coefficient row [p | p_k · c_k]: one GEMV per car
  // instead of forming the 3n×(K + C) Jacobian. d p_k = H_k + c_k · H_{B_k}, d c_k = p_k · H_{B_k}.
  const int K = num_clusters();
  Eigen::RowVectorXd H(S.rows());
  for (Eigen::Index i = 0; i < N; ++i) {
    H.noalias() = grad.row(i) * S.transpose();
    for (int k = 0; k < K; ++k) {
      const auto Hb = H.segment(K + offsets_[k], components_[k]);
      d_probs(i, k) = H(k) + coeffs.row(i).segment(offsets_[k], components_[k]).dot(Hb);
      d_coeffs.row(i).segment(offsets_[k], components_[k]) = probs(i, k) * Hb;
    }
  }
}

void ShapeBasis::blend_backward_batch(const Eigen::Ref<const RowMatrixXd>& probs,
                                      const Eigen::Ref<const RowMatrixXd>& coeffs,
                                      const Eigen::Ref<const RowMatrixXd>& grad,
                                      Eigen::Ref<RowMatrixXd> d_probs,
                                      Eigen::Ref<RowMatrixXd> d_coeffs) const {
  backward_of(S_, probs, coeffs, grad, d_probs, d_coeffs);
}

void ShapeBasis::blend_landmarks_backward_batch(const Eigen::Ref<const RowMatrixXd>& probs,
                                                const Eigen::Ref<const RowMatrixXd>& coeffs,
                                                const Eigen::Ref<const RowMatrixXd>& grad,
                                                Eigen::Ref<RowMatrixXd> d_probs,
                                                Eigen::Ref<RowMatrixXd> d_coeffs) const {
  backward_of(S_landmarks_, probs, coeffs, grad, d_probs, d_coeffs);
}

void ShapeBasis::landmarks_backward_batch(const Eigen::Ref<const RowMatrixXd>& grad,
                                          Eigen::Ref<RowMatrixXd> d_vertices) const {
  if (grad.cols() != 3 * kNumCarKeypoints || d_vertices.rows() != grad.rows() ||
      d_vertices.cols() != S_.cols())
    throw Error("landmarks backward: expected the gradient N×198 and the output N×" +
                std::to_string(S_.cols()) + ", got " + std::to_string(grad.rows()) + "×" +
                std::to_string(grad.cols()) + " and " + std::to_string(d_vertices.rows()) + "×" +
                std::to_string(d_vertices.cols()));
  d_vertices.setZero();
  for (int j = 0; j < kNumCarKeypoints; ++j)
    for (LandmarkMap::InnerIterator it(L_, j); it; ++it)
      d_vertices.middleCols(3 * it.col(), 3) += it.value() * grad.middleCols(3 * j, 3);
}

Eigen::MatrixXd ShapeBasis::blend(const Eigen::VectorXd& probs, const Eigen::VectorXd& coeffs) const {
  RowMatrixXd row(1, S_.cols());
  blend_batch(probs.transpose(), coeffs.transpose(), row);
  return Eigen::Map<const RowMatrixXd>(row.data(), num_vertices_, 3);
}

void ShapeBasis::landmarks_batch(const Eigen::Ref<const RowMatrixXd>& V, Eigen::Ref<RowMatrixXd> out) const {
  if (V.cols() != S_.cols())
    throw Error("landmarks: meshes must be N×" + std::to_string(S_.cols()) + ", got N×" +
                std::to_string(V.cols()));
  if (out.rows() != V.rows() || out.cols() != 3 * kNumCarKeypoints)
    throw Error("landmarks: output must be " + std::to_string(V.rows()) + "×198");
  out.setZero();
  for (int j = 0; j < kNumCarKeypoints; ++j)
    for (LandmarkMap::InnerIterator it(L_, j); it; ++it)
      out.middleCols(3 * j, 3) += it.value() * V.middleCols(3 * it.col(), 3);
}

Eigen::MatrixXd ShapeBasis::landmarks(const Eigen::MatrixXd& V) const {
  if (V.rows() != num_vertices_ || V.cols() != 3)
    throw Error("landmarks: the mesh must be " + std::to_string(num_vertices_) + "×3, got " +
                std::to_string(V.rows()) + "×" + std::to_string(V.cols()));
  return L_ * V;
}

Eigen::MatrixXd ShapeBasis::blend_landmarks(const Eigen::VectorXd& probs,
                                            const Eigen::VectorXd& coeffs) const {
  check_inputs(probs.transpose(), coeffs.transpose());
  const int K = num_clusters();
  Eigen::RowVectorXd a(K + num_components_);
  for (int k = 0; k < K; ++k) {
    a(k) = probs(k);
    a.segment(K + offsets_[k], components_[k]) =
        probs(k) * coeffs.segment(offsets_[k], components_[k]).transpose();
  }
  const Eigen::RowVectorXd L = a * S_landmarks_;
  return Eigen::Map<const RowMatrixXd>(L.data(), kNumCarKeypoints, 3);
}

BlendJacobian ShapeBasis::jacobian_of(const RowMatrixXd& S, const Eigen::VectorXd& probs,
                                      const Eigen::VectorXd& coeffs) const {
  check_inputs(probs.transpose(), coeffs.transpose());
  const int K = num_clusters();
  BlendJacobian J;
  J.d_probs.resize(S.cols(), K);
  J.d_coeffs.resize(S.cols(), num_components_);
  for (int k = 0; k < K; ++k) {
    const auto Bk = S.middleRows(K + offsets_[k], components_[k]);
    J.d_probs.col(k) = (S.row(k) + coeffs.segment(offsets_[k], components_[k]).transpose() * Bk).transpose();
    J.d_coeffs.middleCols(offsets_[k], components_[k]) = probs(k) * Bk.transpose();
  }
  return J;
}

BlendJacobian ShapeBasis::blend_jacobian(const Eigen::VectorXd& probs, const Eigen::VectorXd& coeffs) const {
  return jacobian_of(S_, probs, coeffs);
}

BlendJacobian ShapeBasis::landmark_jacobian(const Eigen::VectorXd& probs,
                                            const Eigen::VectorXd& coeffs) const {
  return jacobian_of(S_landmarks_, probs, coeffs);
}

}  // namespace shape
