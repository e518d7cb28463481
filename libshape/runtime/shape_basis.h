#pragma once
// A shape bundle at run time: GSNet's divide-and-conquer shape space, loaded from a bundle folder, and the
// blend that turns a network's cluster probabilities p (K) and PCA coefficients c into a mesh:
//
//   V = scale · Σ_k p_k · (mean_k + c_k · B_k)        (GSNet's formula; B_k is n_k × 3n, rows orthonormal)
//
// Bundle layout (ours from `shapekit pca` and GSNet's release alike):
//   merge_mean_car_shape/merge_mean_car_model_{k}.obj   cluster mean shapes, k = 0, 1, ... (same faces)
//   pca_components/new_merge_{k}_components.npy         (n_k, n, 3) float64, rows orthonormal
//   kpts_mapping/kpts_mapping.npy                       (66, T, 2) (vertex id, votes), int64 or GSNet's '<U4'
//   wheels.json                                         optional (libshape/runtime/wheel_regions.h); when
//                                                       absent the regions are derived at load
//   kpts_mapping/surface_points.json                    optional: the landmarks as surface points
//                                                       (libshape/landmarks/surface_points.h), used with
//                                                       LandmarkKind::SurfacePoint
// The coefficients of all clusters are one concatenated vector c = [c_0 | c_1 | ... ] of length
// num_components() = Σ n_k, c_k at component_offset(k). `scale` multiplies the file's coordinates (GSNet's
// release is at 0.35: load it with scale = 1/0.35 for metres); coefficients keep the files' meaning.
//
// Batched calls take row-major N×K, N×C and write N×3n (each row a mesh, vertex-major x, y, z), the layout
// of a C-contiguous (N, n, 3) array, so the Python bindings hand numpy buffers through without copies.
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "libshape/landmarks/landmark_map.h"
#include "libshape/runtime/wheel_regions.h"

namespace shape {

using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Which point stands for a keypoint: its landmark vertex (kpts_mapping.npy[k, 0, 0], GSNet's definition) or
// the surface point refined from it (kpts_mapping/surface_points.json). Either way landmark extraction is
// the fixed sparse linear map landmark_map(), so every landmark Jacobian stays linear in the vertices.
enum class LandmarkKind { Vertex, SurfacePoint };

struct ShapeBasisOptions {
  double scale = 1.0;  // multiplies every coordinate read (1/0.35 for GSNet's release)
  LandmarkKind landmarks = LandmarkKind::Vertex;
};

// d vec(V) / d(probs, coeffs), rows in vec(V) order (vertex i, axis a → row 3i + a).
struct BlendJacobian {
  Eigen::MatrixXd d_probs;   // 3n × K
  Eigen::MatrixXd d_coeffs;  // 3n × C
};

class ShapeBasis {
 public:
  // Loads and checks a bundle folder. Throws shape::Error naming the file and the reason on: a missing
  // file (no cluster 0, a mean shape without its basis or the reverse, no kpts_mapping.npy), unreadable or
  // malformed content, vertex counts or faces that differ between files, a basis that is not (n_k, n, 3)
  // or has no rows or non-finite values or rows that are not orthonormal (|B Bᵀ − I| > 1e-8), a landmark
  // table that is not (66, T, 2) or names a vertex out of range, an invalid wheels.json, or a scale that is
  // not positive and finite; an invalid keypoints.json (libshape/landmarks/keypoint_semantics.h) or one whose
  // landmarks differ from the table's; an invalid mirror.npy; with LandmarkKind::SurfacePoint, a missing or
  // invalid kpts_mapping/surface_points.json (unreadable, another vertex or face count, a point whose corners
  // are not its face's, weights that are negative or do not sum to 1, a point without a face, or refined from
  // another vertex than the table's landmark).
  static ShapeBasis load(const std::filesystem::path& dir, const ShapeBasisOptions& options = {});

  int num_clusters() const { return static_cast<int>(components_.size()); }
  int num_vertices() const { return num_vertices_; }
  int num_components() const { return num_components_; }
  int components(int k) const { return components_.at(k); }
  int component_offset(int k) const { return offsets_.at(k); }
  double scale() const { return scale_; }
  const Eigen::MatrixXi& faces() const { return F_; }
  const Eigen::VectorXi& landmark_ids() const {
    return landmarks_;
  }  // 66 vertex ids (each keypoint's top vote)
  const WheelRegions& wheel_regions() const { return wheels_; }
  LandmarkKind landmark_kind() const { return landmark_kind_; }
  // 66 × n: row j holds landmark j's weights on the vertices (e_v for a vertex, barycentric weights for a
  // surface point); landmarks(V) = L·V, unscaled (V carries the bundle's scale).
  const LandmarkMap& landmark_map() const { return L_; }
  // The surface points (kpts_mapping/surface_points.json), empty when not loaded (LandmarkKind::Vertex).
  const std::vector<SurfacePoint>& surface_points() const { return surface_points_; }
  // The 66 keypoint names (keypoints.json; ApolloCar3D's, data/apollocar3d_keypoints.json, for a bundle
  // without one such as GSNet's release), the left/right flip pairs (a, b), a < b, and each landmark's
  // confidence in [0, 1] (both empty without keypoints.json), and the template's vertex mirror map
  // (mirror.npy; empty when the bundle has none).
  const std::vector<std::string>& keypoint_names() const { return keypoint_names_; }
  const std::vector<std::array<int, 2>>& flip_pairs() const { return flip_pairs_; }
  const Eigen::VectorXd& landmark_confidence() const { return confidence_; }
  const Eigen::VectorXi& mirror_map() const { return mirror_; }
  // Mean shapes and bases stacked, scaled: rows 0..K-1 are mean_k, row K + c is component c. (K + C) × 3n.
  const RowMatrixXd& stacked() const { return S_; }

  // One car: probs (K), coeffs (C) → V (n×3). Throws shape::Error on wrong sizes or non-finite values.
  Eigen::MatrixXd blend(const Eigen::VectorXd& probs, const Eigen::VectorXd& coeffs) const;
  // N cars: probs N×K, coeffs N×C → out N×3n (a product with the stacked basis; single-threaded, each car
  // bit-identical to its blend alone). Throws as blend, and when out is not N×3n.
  void blend_batch(const Eigen::Ref<const RowMatrixXd>& probs, const Eigen::Ref<const RowMatrixXd>& coeffs,
                   Eigen::Ref<RowMatrixXd> out) const;

  // The 66 landmarks of V (n×3) → 66×3: L·V (landmark_map()). Throws shape::Error when V is not n×3.
  Eigen::MatrixXd landmarks(const Eigen::MatrixXd& V) const;
  // N meshes, rows as blend_batch writes them (N×3n) → out N×198 (66 points × x, y, z).
  void landmarks_batch(const Eigen::Ref<const RowMatrixXd>& V, Eigen::Ref<RowMatrixXd> out) const;

  // The blend's Jacobian at (probs, coeffs); it is linear in coeffs for fixed probs and the reverse.
  // Throws as blend.
  BlendJacobian blend_jacobian(const Eigen::VectorXd& probs, const Eigen::VectorXd& coeffs) const;
  // The same restricted to the 66 landmarks: rows 3j + a for landmark j, axis a (198 rows), computed from
  // the landmark columns of the stacked basis only (cheap enough for per-iteration use).
  BlendJacobian landmark_jacobian(const Eigen::VectorXd& probs, const Eigen::VectorXd& coeffs) const;
  // The 66 landmarks straight from (probs, coeffs), 66×3, without the dense mesh.
  Eigen::MatrixXd blend_landmarks(const Eigen::VectorXd& probs, const Eigen::VectorXd& coeffs) const;
  // N cars: probs N×K, coeffs N×C → out N×198, each row the 66 landmarks of that car's blend (as
  // landmarks_batch writes them) without the dense mesh. Throws as blend_batch, and when out is not N×198.
  void blend_landmarks_batch(const Eigen::Ref<const RowMatrixXd>& probs,
                             const Eigen::Ref<const RowMatrixXd>& coeffs, Eigen::Ref<RowMatrixXd> out) const;

  // Backward passes of the batched calls, for autograd (shapekit.torch): given `grad`, the gradient of a
  // scalar with respect to a call's output, they write its gradient with respect to the call's inputs, per car
  // the transposed Jacobian times grad. Outputs are overwritten.
  //
  // blend_batch: grad N×3n → d_probs N×K, d_coeffs N×C (Jᵀ·grad, J = blend_jacobian). Throws as blend_batch,
  // and when grad, d_probs or d_coeffs is not of those sizes.
  void blend_backward_batch(const Eigen::Ref<const RowMatrixXd>& probs,
                            const Eigen::Ref<const RowMatrixXd>& coeffs,
                            const Eigen::Ref<const RowMatrixXd>& grad, Eigen::Ref<RowMatrixXd> d_probs,
                            Eigen::Ref<RowMatrixXd> d_coeffs) const;
  // blend_landmarks_batch: grad N×198 → d_probs N×K, d_coeffs N×C (J = landmark_jacobian). Throws likewise.
  void blend_landmarks_backward_batch(const Eigen::Ref<const RowMatrixXd>& probs,
                                      const Eigen::Ref<const RowMatrixXd>& coeffs,
                                      const Eigen::Ref<const RowMatrixXd>& grad,
                                      Eigen::Ref<RowMatrixXd> d_probs,
                                      Eigen::Ref<RowMatrixXd> d_coeffs) const;
  // landmarks_batch: grad N×198 → d_vertices N×3n = grad·(L ⊗ I₃), zero but at the landmarks' vertices (a
  // vertex that several keypoints use gets the weighted sum of their gradients). Throws when grad is not N×198 or d_vertices not N×3n.
  void landmarks_backward_batch(const Eigen::Ref<const RowMatrixXd>& grad,
                                Eigen::Ref<RowMatrixXd> d_vertices) const;

 private:
  ShapeBasis() = default;
  void check_inputs(const Eigen::Ref<const RowMatrixXd>& probs,
                    const Eigen::Ref<const RowMatrixXd>& coeffs) const;
  BlendJacobian jacobian_of(const RowMatrixXd& S, const Eigen::VectorXd& probs,
                            const Eigen::VectorXd& coeffs) const;
  // The coefficient rows [p | p_k · c_k] of N cars, N×(K + C): the blend is A · S.
  RowMatrixXd blend_coefficients(const Eigen::Ref<const RowMatrixXd>& probs,
                                 const Eigen::Ref<const RowMatrixXd>& coeffs) const;
  void backward_of(const RowMatrixXd& S, const Eigen::Ref<const RowMatrixXd>& probs,
                   const Eigen::Ref<const RowMatrixXd>& coeffs, const Eigen::Ref<const RowMatrixXd>& grad,
                   Eigen::Ref<RowMatrixXd> d_probs, Eigen::Ref<RowMatrixXd> d_coeffs) const;

  int num_vertices_ = 0;
  int num_components_ = 0;
  double scale_ = 1.0;
  std::vector<int> components_;  // n_k
  std::vector<int> offsets_;     // Σ_{j<k} n_j
  RowMatrixXd S_;                // (K + C) × 3n
  RowMatrixXd S_landmarks_;      // (K + C) × 198, the landmark columns of S_
  Eigen::MatrixXi F_;
  Eigen::VectorXi landmarks_;
  LandmarkKind landmark_kind_ = LandmarkKind::Vertex;
  LandmarkMap L_;
  std::vector<SurfacePoint> surface_points_;
  WheelRegions wheels_;
  std::vector<std::string> keypoint_names_;
  std::vector<std::array<int, 2>> flip_pairs_;
  Eigen::VectorXd confidence_;
  Eigen::VectorXi mirror_;
};

}  // namespace shape
