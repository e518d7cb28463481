#pragma once
// A converted mesh's defects, and the vertices a local repair moves around them (deform/untangle.h,
// deform/local_repair.h, deform/clean_descent.h): the vertices of the offending faces and a few rings of
// their neighbours, closed under the mirror map so that a symmetric mesh is moved symmetrically.
#include <array>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace shape {

// What eval/mesh_quality.h counts as not clean.
struct Defects {
  std::vector<std::array<int, 2>> pairs;  // self-intersecting face pairs (self_intersecting_pairs)
  std::vector<int> flipped;               // faces flipped against the template (flipped_faces)
  std::size_t count() const { return pairs.size() + flipped.size(); }
  // Every face of a pair, then every flipped face, in that order, repeats kept.
  std::vector<int> faces() const;
};

// The defects of (X, F) (n×3, m×3) against the template templV (n×3). Throws as self_intersecting_pairs
// and flipped_faces do.
Defects find_defects(const Eigen::MatrixXd& X, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV);

// Each vertex's neighbours along the edges of F (m×3, a closed oriented manifold over n vertices): a face's
// edge (a, b) gives b to a, so on such a mesh every neighbour appears once. Precondition (not checked):
// indices in [0, n). Never throws (beyond allocation).
std::vector<std::vector<int>> edge_neighbours(const Eigen::MatrixXi& F, Eigen::Index n);

// The vertices of the faces `faces` of F (m×3), grown by `rings` rings of nbr (edge_neighbours of F) and,
// when mirror is not empty (a vertex mirror map, one entry per vertex), closed under it; in increasing
// order. Precondition (not checked: the callers validate their inputs once): face and vertex indices in
// range, rings ≥ 0. Never throws (beyond allocation).
std::vector<int> defect_region(const Eigen::MatrixXi& F, const std::vector<int>& faces,
                               const std::vector<std::vector<int>>& nbr, int rings,
                               const Eigen::VectorXi& mirror);

// How many rows of `after` differ from those of `before` (both n×3) and the largest distance between a
// row and its former self: what a repair moved. Precondition (not checked): the same shape. Never throws.
struct VertexMoves {
  int moved = 0;
  double max_distance = 0;
};
VertexMoves vertex_moves(const Eigen::MatrixXd& before, const Eigen::MatrixXd& after);

}  // namespace shape
