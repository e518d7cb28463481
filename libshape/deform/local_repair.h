#pragma once
// The orientation repair of thin parts, local and in the vertices. After the stages a conversion can leave
// faces flipped against the template and sheets crossed. The global orientation repair raises the
// orientation barrier over the whole mesh through the parametrization's unknowns, which moves every vertex
// and, on thin parts, the very edges their silhouettes are made of (docs/conversion.md, "Thin parts", sixth
// round). This repair raises the barrier the same way, round by round, but moves only the vertices of the
// defective faces (flipped, or in a self-intersecting pair) and a few rings around them, in the vertices
// themselves, on the conversion's whole objective: the silhouettes still pull on the vertices it moves, and
// the rest of the mesh stays where the fit put it.
#include <functional>
#include <string>

#include <Eigen/Core>

namespace shape {

struct LocalRepairOptions {
  int rounds = 3;      // rounds at most, the caller's barrier raised before each (≥ 0; 0: nothing moves)
  int steps = 50;      // Adam steps per round (≥ 1)
  int rings = 4;       // rings of neighbours grown around the defective faces' vertices (≥ 0)
  double lr = 2.5e-4;  // Adam's learning rate, in V's units (> 0, finite)
  double beta1 = 0.9;  // Adam's moment decay rates, [0, 1)
  double beta2 = 0.999;
};

struct LocalRepairResult {
  int rounds = 0;                                         // rounds run
  int steps = 0;                                          // Adam steps taken, over all rounds
  int moved_vertices = 0;                                 // vertices that moved
  int flipped_before = 0, self_intersections_before = 0;  // at the start
  int flipped = 0, self_intersections = 0;                // at the end (0 and 0: clean)
  double max_displacement = 0;                            // the largest vertex move, in V's units
};

// The objective of round `round` (0-based; the caller raises its barrier for each) at X (n×3), with its
// gradient written to G (n×3, overwritten).
using RoundObjective = std::function<double(const Eigen::MatrixXd& X, int round, Eigen::MatrixXd& G)>;

// V0 (n×3): the converted mesh; F (m×3): its faces, a closed oriented manifold; templV (n×3): the template,
// whose face normals define "flipped"; mirror: empty, or the template's vertex mirror map of a mesh kept
// symmetric about x = 0, in which case the moved set is closed under it, the gradient symmetrized and every
// step written back as exact mirror images. Each round takes the region of the defects it starts from
// (deform/defect_region.h: the defective faces' vertices grown by `rings`) and `steps` Adam steps of
// `objective` over it, the gradient elsewhere zeroed (one Adam state for all rounds); it stops after the
// first round that leaves no flipped face and no self-intersecting pair, or after `rounds`. V (n×3) is
// overwritten with the result, which may still have defects (the result says how many): the final repair
// (deform/untangle.h) comes after it. A clean V0 comes back bit for bit, with 0 rounds. Deterministic.
// Throws shape::Error when V0 or templV is not n×3 or not finite, F is not m×3 with indices in [0, n),
// mirror is neither empty nor of size n with entries in [0, n), an option is out of range, or the objective
// or its gradient is not finite at a step; as self_intersecting_pairs does (F not a manifold); exceptions of
// `objective` pass through.
LocalRepairResult local_orientation_repair(const Eigen::MatrixXd& V0, const Eigen::MatrixXi& F,
                                           const Eigen::MatrixXd& templV, const Eigen::VectorXi& mirror,
                                           const LocalRepairOptions& options, const RoundObjective& objective,
                                           Eigen::MatrixXd& V);

// One line for logs ("local repair: …", lengths in the result's units), or "" when no round ran. Never throws.
std::string describe_repair(const LocalRepairResult& r);

}  // namespace shape
