#pragma once
// The final repair of a deformed template: self-intersecting face pairs and faces flipped against the
// template removed by local, geometric untangling. Thin parts (wings, frames) force the two sheets of the
// surface within a pixel of each other, and where the silhouette fit crosses them or turns a face over, the
// optimizer has no term that uncrosses them (the orientation barrier only sees each face alone, and its
// repair rounds can leave a few faces flipped). Each round finds the offending faces with eval's counters
// (eval/mesh_quality.h: self_intersecting_pairs, flipped_faces), takes their vertices grown by `ring` rings
// of neighbours (the region), moves only those, and keeps the first move that leaves fewer defects (and,
// for the barrier, no more self-intersecting pairs), smallest moves first:
//   1. where faces are flipped: Adam on the orientation barrier (deform/orientation_barrier.h, margin
//      barrier_margin) over the region, barrier_steps steps at a learning rate of 0.01, then 0.03, then
//      0.1 × the mean edge length; only vertices of faces below the margin feel it, so it tilts the flipped
//      faces back rather than smoothing a wing's edge away;
//   2. an umbrella step (each region vertex towards its neighbours' mean, Jacobi), first tangential (less
//      its component along the vertex normal, so an edge slides instead of retracting), then full, each at
//      the fractions min_step, 2·min_step, ... up to 1 of the way;
//   3. none did (a stall): the full umbrella step at `step`, and the ring grows by one for the rounds after.
// Rounds stop once none is left, or after `rounds`; the result says whether the mesh is clean. A mesh
// without a defect is returned unchanged, bit for bit.
#include <string>

#include <Eigen/Core>

namespace shape {

struct UntangleOptions {
  int rounds = 60;               // rounds at most (0: nothing is moved, the defects are only counted)
  int ring = 0;                  // neighbour rings added around the offending faces' vertices (+1 per stall)
  int barrier_steps = 200;       // Adam steps per learning rate of the barrier move (0: no barrier move)
  double barrier_margin = 0.05;  // the barrier's margin, [0, 1)
  double min_step = 0.125;       // the smallest umbrella fraction tried; they double up to 1, (0, 1]
  double step = 0.5;             // the umbrella fraction taken on a stall, (0, 1]
};

// What the repair found and did. Lengths in V's units.
struct UntangleResult {
  int self_intersections_before = 0, flipped_before = 0;  // at the start
  int self_intersections = 0, flipped = 0;                // at the end (0 and 0: clean)
  int rounds = 0;                                         // rounds that moved vertices
  int stalls = 0;                                         // of them, rounds that grew the ring
  int faces = 0;                // distinct faces found flipped or in a self-intersecting pair in any round
  int moved_vertices = 0;       // distinct vertices moved
  double max_displacement = 0;  // the largest distance of a vertex from its input position
  bool clean() const { return self_intersections == 0 && flipped == 0; }
};

// V (n×3): the deformed template; F (m×3): its faces (the template's: closed oriented manifold); templV
// (n×3): the template, whose face normals define "flipped" (count_flipped_faces). mirror: empty, or the
// template's vertex mirror map (template/mirror_map.h) of a mesh kept symmetric about x = 0; the moved set
// is then closed under it and each pair is written back as exact mirror images (vertices mapped to
// themselves put on x = 0), so a symmetric conversion stays symmetric. out (n×3) is overwritten; when V
// has no defect, or rounds is 0, out == V exactly. Deterministic (no randomness, fixed visiting order).
// Throws shape::Error when V or templV is not n×3 or not finite, F is not m×3 with indices in [0, n),
// mirror is neither empty nor of size n with entries in [0, n), an option is out of range (rounds or
// ring or barrier_steps < 0, barrier_margin outside [0, 1), min_step or step outside (0, 1]), a template
// face is degenerate (as OrientationBarrier), or as self_intersecting_pairs does (F not a manifold).
UntangleResult untangle(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV,
                        const Eigen::VectorXi& mirror, const UntangleOptions& options, Eigen::MatrixXd& out);

// The log's words on a repair: "" when there was nothing to repair, else what it found and did (lengths
// in the result's units, written as metres: DeformResult::untangle's). Never throws beyond std::bad_alloc.
std::string describe_repair(const UntangleResult& r);

// "" when r is clean, else a warning naming what is left, so that no mesh stays unclean silently.
std::string untangle_warning(const UntangleResult& r);

}  // namespace shape
