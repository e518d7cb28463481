#pragma once
// A 3D term of the conversion: it pulls the deforming template's vertices onto the CAD's outer surface.
// Silhouettes constrain only the visual hull, so where the car is concave (wheel arches, the gaps between
// bumper and body, the windscreen's recess) a silhouette-only fit spans the hollow; this term draws those
// vertices into it, which the surface-distance evaluation measures (eval/evaluate_conversion.h, accuracy).
//
// E = mean over vertices i of ρ(d_i), d_i the distance from vertex i to the nearest target triangle and
// ρ(d) = sqrt(d² + ε²) − ε (pseudo-Huber: quadratic below ε, so no jitter at the surface, linear above, so
// vertices the silhouettes hold away from the target, e.g. across a thin antenna, pull with bounded force).
// dE/dv_i = (v_i − p_i) / (n · sqrt(d_i² + ε²)), p_i the nearest point (the gradient of the distance to a
// fixed set, wherever the nearest point is unique).
#include <vector>

#include <Eigen/Core>

#include "libshape/mesh/closest_point_tree.h"

namespace shape {

class SurfaceAttraction {
 public:
  // Target: the faces of (V, F) with use_face[f] true (all when empty); epsilon in the units of V.
  // Throws shape::Error as ClosestPointTree, or when epsilon is not positive.
  SurfaceAttraction(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::vector<bool>& use_face,
                    double epsilon);

  // Returns E for the vertices X (n×3) and ADDS weight · dE/dX to grad (n×3) when grad is not null.
  // Remembers each vertex's nearest point as the next call's search hint (the answer does not depend on
  // it), so it is not const; runs over the vertices in parallel unless called inside a parallel region.
  double accumulate(const Eigen::MatrixXd& X, double weight = 1.0, Eigen::MatrixXd* grad = nullptr);

  // Half the nearest-point queries for vertices kept mirror-symmetric about x = 0 (the symmetric
  // conversion, deform/vertex_parametrization.h): mirror (n entries, an involution, vertex i's mirror
  // image, itself on the plane; template/mirror_map.h) makes accumulate() query one vertex of each pair and
  // give its partner the mirrored answer (ρ equal, gradient with x negated); vertices on the plane are
  // queried themselves. Which vertex of a pair is queried alternates from call to call, so over two
  // consecutive calls both halves of the target are used. Exact (the same E and gradient as without) when
  // X is mirror-symmetric under `mirror` and the target surface is symmetric about x = 0; for a nearly
  // symmetric CAD it is the full term with each side's nearest point taken from the other side's in turn
  // (docs/conversion.md measures the effect). Empty: every vertex is queried (the default). Throws
  // shape::Error when an entry is out of range or the map is not an involution; accumulate() throws when
  // X's rows differ from the map's size.
  void set_mirror(Eigen::VectorXi mirror);
  // Nearest points queried on every `interval`-th accumulate() call only (the first call always queries);
  // the calls between reuse each vertex's last nearest point as a fixed correspondence, E and its gradient
  // taken with that point (ICP's fixed-correspondence step; the vertices move little from step to step).
  // With a mirror map the side queried alternates between the querying calls. 1 (the default): every call
  // queries. Throws shape::Error when interval < 1.
  void set_query_interval(int interval);

 private:
  ClosestPointTree tree_;
  double epsilon_;
  Eigen::MatrixXd hint_;    // n×3, empty before the first call
  Eigen::VectorXi mirror_;  // empty: no pairing
  int interval_ = 1;
  long calls_ = 0;  // accumulate() calls; querying ones (and among them the side) follow from it
};

}  // namespace shape
