#pragma once
// Final clean-up of a deformed template: self-intersecting face pairs and faces flipped against the
// template removed by local smoothing. Thin parts (wings, frames) force the two sheets of the surface
// within a pixel of each other, and where the silhouette fit crosses them or turns a face over, the
// optimizer has no term that uncrosses them (the orientation barrier only sees each face alone). Each round
// finds the offending faces (eval/mesh_quality.h: self_intersecting_pairs, flipped_faces), takes their
// vertices grown by `ring` rings of neighbours, and moves each of them `step` of the way to the mean of its
// neighbours (uniform Laplacian, Jacobi), `smooth_iterations` times; rounds stop once none is left. Only
// the vertices around a defect move, so a mesh without one is returned unchanged.
#include <Eigen/Core>

namespace shape {

struct UntangleOptions {
  int rounds = 30;  // detection + smoothing rounds at most (0: nothing is done)
  int ring = 1;     // neighbour rings added around the offending faces' vertices, grown by one
                    // every `grow_every` rounds that still find a defect
  int grow_every = 5;
  double step = 0.5;          // fraction of the way to the neighbours' mean, (0, 1]
  int smooth_iterations = 3;  // smoothing passes per round
};

struct UntangleResult {
  int self_intersections_before = 0, flipped_before = 0;  // at the start
  int self_intersections = 0, flipped = 0;                // at the end
  int rounds = 0;                                         // rounds that smoothed
  int moved_vertices = 0;                                 // distinct vertices moved
};

// V (n×3): the deformed template; F (m×3): its faces (the template's: closed oriented manifold); templV
// (n×3): the template, whose face normals define "flipped" (count_flipped_faces). mirror: empty, or the
// template's vertex mirror map (template/mirror_map.h) of a mesh kept symmetric about x = 0; the moved set
// is then closed under it and each pair is written back as exact mirror images (vertices mapped to
// themselves put on x = 0), so a symmetric conversion stays symmetric. out (n×3) is overwritten.
// Deterministic. Throws shape::Error when V or templV is not n×3 or not finite, F is not m×3 with indices
// in [0, n), mirror is neither empty nor of size n with entries in [0, n), an option is out of range
// (rounds, ring, grow_every < 0 or grow_every = 0 with rounds > 0, step outside (0, 1], smooth_iterations
// < 1), or as self_intersecting_pairs does.
UntangleResult untangle(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV,
                        const Eigen::VectorXi& mirror, const UntangleOptions& options, Eigen::MatrixXd& out);

}  // namespace shape
