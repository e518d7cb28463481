#pragma once
// The other direction of the conversion's 3D term (deform/surface_attraction.h pulls each vertex of the
// deforming mesh onto the CAD's outer surface: accuracy): fixed sample points of the CAD's outer surface
// pull the nearest point of the deforming mesh towards them (completeness, the larger half of the
// evaluation's Chamfer distance, eval/evaluate_conversion.h), after the two-sided chamfer loss of
// PyTorch3D's mesh fitting. Where the CAD has parts the mesh does not reach (a mirror, the bumper's lip,
// the step into a wheel arch), no vertex is near them for the one-sided term to pull.
//
// E = mean over samples j of w_j · ρ(|q_j − p_j|), p_j the sample, w_j its weight (1, or set_inside_weight's
// for a sample behind its face) and q_j = Σ_k b_jk · X(F(f_j, k)) the point of face f_j at barycentric
// coordinates b_j, ρ(d) = sqrt(d² + ε²) − ε as in the one-sided term.
// dE/dX(F(f_j, k)) = w_j b_jk (q_j − p_j) / (s · sqrt(d_j² + ε²)), s the number of samples: exact for fixed
// (f_j, b_j, w_j), linear in the vertices. The correspondence (f_j, b_j) is the nearest point of the faces
// around the vertex nearest to p_j (a k-d tree of the vertices, FLANN, rebuilt at each query): the exact
// nearest point of the mesh wherever the nearest face touches the nearest vertex, which holds on the
// template's evenly sized faces but for rare cases near long faces (then a point at most as far as the
// nearest vertex). Correspondences are re-queried on every `interval`-th call only and kept in between
// (the vertices move little from step to step); where the nearest vertex stays the same, the gradient of
// the re-queried term is the same as the fixed one (the nearest point is a minimum over b).
#include <vector>

#include <Eigen/Core>

namespace shape {

class SurfaceCompleteness {
 public:
  // samples: s×3 points on the target surface, in the frame of the vertices; F: the deforming mesh's
  // faces (m×3, indices into its n vertices, every vertex on at least one face); epsilon > 0 in the units
  // of the samples. Throws shape::Error when samples is empty, not s×3 or not finite, F is empty or not
  // m×3, n < 1, an index is outside [0, n), a vertex is on no face, or epsilon is not positive and finite.
  SurfaceCompleteness(const Eigen::MatrixXd& samples, const Eigen::MatrixXi& F, int n, double epsilon);

  // Returns E for the vertices X (n×3) and ADDS weight · dE/dX to grad (n×3) when grad is not null.
  // Queries the correspondences on the first call and on every `interval`-th call after it, reusing them
  // between, so it is not const. Throws shape::Error when X is not n×3 or not finite (on a querying call),
  // or grad is not n×3.
  double accumulate(const Eigen::MatrixXd& X, double weight = 1.0, Eigen::MatrixXd* grad = nullptr);

  // For vertices kept mirror-symmetric about x = 0 (the symmetric conversion,
  // deform/vertex_parametrization.h): on (true) each querying call takes the samples of one side only
  // (x ≥ 0 and x < 0 in turn) and E is their mean; for a target symmetric about x = 0 that is the full
  // term as a function of the shared unknowns (the other side's samples would pull the mirror images the
  // same way, and the parametrization's chain rule sums the two), with about half the queries; for a
  // nearly symmetric CAD each side enters every other query. Off (the default): every sample.
  void set_mirror(bool on);
  // Correspondences re-queried every `interval`-th accumulate() call (1: every call, the default). Throws
  // shape::Error when interval < 1.
  void set_query_interval(int interval);
  // The weight of a sample behind the face of its nearest mesh point (against that face's normal, the
  // faces wound outwards as the template's are: CAD surface inside the mesh, e.g. a recess the mesh spans
  // or a part seen through an opening) relative to one in front (1); decided at each query and kept with
  // the correspondence, so the term stays smooth between queries. E is then the mean over the samples of
  // the weighted ρ. 1: every sample alike (the default). Throws shape::Error when w is negative or not
  // finite.
  void set_inside_weight(double w);

  // The current correspondences (after at least one call): the face of each active sample (−1 for a
  // sample of the side not used until the next query), its barycentric coordinates (s×3) and its weight
  // (1, or the inside weight for a sample behind its face).
  const Eigen::VectorXi& faces() const { return face_; }
  const Eigen::MatrixXd& barycentric() const { return bary_; }
  const Eigen::VectorXd& sample_weights() const { return sample_weight_; }

 private:
  void query(const Eigen::MatrixXd& X, int side);

  Eigen::MatrixXd samples_;
  Eigen::MatrixXi F_;
  int n_;
  double epsilon_;
  std::vector<int> ring_start_, ring_;  // faces around each vertex (CSR)
  Eigen::VectorXi face_;                // per sample, −1 when inactive
  Eigen::MatrixXd bary_;
  Eigen::VectorXd sample_weight_;
  int active_ = 0;  // samples with a face
  bool mirror_ = false;
  int interval_ = 1;
  long calls_ = 0;
  double inside_weight_ = 1;
};

}  // namespace shape
