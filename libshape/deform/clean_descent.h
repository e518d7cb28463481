#pragma once
// Descent on a conversion's objective that keeps a clean embedding clean. The repairs that make a converted
// mesh clean (the orientation repair, the final repair of deform/untangle.h) move vertices without regard to
// the silhouettes, and on thin parts, whose silhouettes are made of the very edges they move, that costs
// IoU (docs/conversion.md, "Thin parts", fifth round). These steps go back down the objective from the
// repaired mesh, in the vertices themselves: after each Adam step the step is undone at every vertex of a
// face it left flipped against the template or in a self-intersecting pair (eval/mesh_quality.h's
// counters), and at their mirror images, again until no such face is left. Undoing every vertex restores
// the clean mesh before the step, so each step ends clean, and so does the descent.
#include <functional>

#include <Eigen/Core>

namespace shape {

struct CleanDescentOptions {
  int steps = 200;     // Adam steps (≥ 0)
  double lr = 2.5e-4;  // Adam's learning rate, in V's units (> 0, finite)
  double beta1 = 0.9;  // Adam's moment decay rates, [0, 1)
  double beta2 = 0.999;
};

struct CleanDescentResult {
  int steps = 0;   // steps taken (fewer than asked when the objective turned non-finite)
  int undone = 0;  // vertex moves undone, over all steps (a vertex and its mirror image count once)
  double loss_before = 0, loss_after = 0;  // the objective at the start and at the last accepted mesh
};

// The objective at X (n×3) with its gradient written to G (n×3, overwritten).
using ObjectiveGradient = std::function<double(const Eigen::MatrixXd& X, Eigen::MatrixXd& G)>;

// V0 (n×3): a clean mesh (no face of F flipped against templV's, no self-intersecting face pair); F (m×3):
// its faces, a closed oriented manifold; templV (n×3): the template, whose face normals define "flipped";
// mirror: empty, or the template's vertex mirror map of a mesh kept symmetric about x = 0, in which case
// the gradient is symmetrized (the mean of a vertex's and its mirrored image's) and every step written
// back as exact mirror images (vertices mapped to themselves kept on x = 0). V (n×3) is overwritten with
// the last accepted mesh; it is clean. A step at which the objective or its gradient is not finite ends
// the descent there. Deterministic.
// Throws shape::Error when V0 or templV is not n×3 or not finite, F is not m×3 with indices in [0, n),
// mirror is neither empty nor of size n with entries in [0, n), V0 is not clean, an option is out of range
// (steps < 0, lr not positive and finite, β outside [0, 1)), or as self_intersecting_pairs does (F not a
// manifold); exceptions of `objective` pass through.
CleanDescentResult clean_descent(const Eigen::MatrixXd& V0, const Eigen::MatrixXi& F,
                                 const Eigen::MatrixXd& templV, const Eigen::VectorXi& mirror,
                                 const CleanDescentOptions& options, const ObjectiveGradient& objective,
                                 Eigen::MatrixXd& V);

}  // namespace shape
