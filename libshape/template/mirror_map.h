#pragma once
// The left-right mirror symmetry of a template: which vertex is the mirror image of which, and which face.
// Cars are mirror-symmetric about their width axis (x in the CAD frame, docs/foundation.md); a template with
// the same symmetry lets conversion keep mirror pairs exact, PCA keep means and modes symmetric, and the
// landmark table pair left and right keypoints. The default template (spherified cube) is exact about all
// three axes; SoftRas's sphere_1352.obj, GSNet's template, has no mirror pairs.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace shape {

struct MirrorMap {
  // vertex (n): vertex i's mirror image is vertex(i); vertex(vertex(i)) == i; a vertex on the plane maps
  // to itself. Empty when some vertex has no mirror image (then `reason` says why).
  Eigen::VectorXi vertex;
  // face (m, filled with vertex): face f = (a, b, c) mirrors to face(f), the face (vertex(a), vertex(c),
  // vertex(b)) up to a cyclic rotation (mirroring reverses orientation), or −1 where that triangle is not a
  // face of F. A quad that straddles the plane cannot be split into two triangles symmetrically (its two
  // diagonals swap under the mirror), so a template whose grid has such quads has −1 entries there: the
  // default template (15 × 15 quads per cube face, odd) has a column of 15 of them on each of the four cube
  // faces that the plane x = 0 cuts, 120 faces at least.
  Eigen::VectorXi face;
  double plane_x = 0;          // the mirror plane x = plane_x, in the input's coordinates
  int on_plane = 0;            // vertices that are their own mirror
  double max_error = 0;        // largest |mirror(V_i) − V_vertex(i)| / bounding-box diagonal over all i
  int unmatched_vertices = 0;  // vertices with no unique mirror image within the tolerance
  int unmatched_faces = 0;     // faces whose mirror image is not a face (face(f) == −1)
  std::string reason;          // why `vertex` is empty (one line); empty when it is filled
  bool symmetric() const { return vertex.size() > 0; }
};

// Mirror map of the mesh (V: n × 3, F: m × 3, 0-based) about the plane x = (min x + max x) / 2, which is
// the mirror plane of any mirror-symmetric point set. Vertex j mirrors vertex i when
// |(2·plane_x − x_i, y_i, z_i) − V_j| ≤ tolerance · (bounding-box diagonal), the match being unique (two
// candidates within the tolerance fail the vertex as ambiguous). The mesh is symmetric when every vertex has
// a mirror and the map is an involution; the face map then says which faces mirror onto faces. Otherwise
// the result is empty with the counts and `reason` filled (a one-line sentence). O(n log n + m log m).
// Throws shape::Error when V is empty, holds a non-finite coordinate, F has an index outside [0, n), or
// tolerance is not in (0, 0.5).
MirrorMap mirror_map(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, double tolerance = 1e-9);

// Mean distance between a mesh's vertices mirrored about x = plane_x and their mirror partners' positions,
// (1/n) Σ_i |(2·plane_x − x_i, y_i, z_i) − V_map(i)|, in V's units: 0 for a mesh whose vertex layout keeps
// the template's mirror pairs exact. Throws shape::Error when map.size() != V.rows() or an entry is outside
// [0, n).
double mirror_asymmetry(const Eigen::MatrixXd& V, const Eigen::VectorXi& map, double plane_x);

// Makes X (n×3, changed in place) exactly mirror-symmetric about x = 0 over the pairs of `map` (a
// MirrorMap::vertex of X's topology, or empty: X is left as it is) that `vertices` names, by either of a
// pair's two ids: the pair's vertex of the larger id becomes the image (−x, y, z) of the smaller's, and a
// vertex mapped to itself goes onto x = 0. Precondition (not checked: the
// callers validate their map once): map is empty or of size n with entries in [0, n) that form an
// involution, and `vertices` in [0, n). Never throws.
void write_mirror_images(const Eigen::VectorXi& map, const std::vector<int>& vertices, Eigen::MatrixXd& X);

// The gradient G (n×3, changed in place) of a function of a mesh, symmetrized over the mirror pairs of map
// (as write_mirror_images; empty: G is left as it is): each vertex gets the mean of its own gradient and its
// image's mirrored (x is odd across the plane, y and z even), so a step along G keeps a symmetric mesh
// symmetric; a vertex mapped to itself keeps its y and z and gets 0 in x. Precondition as
// write_mirror_images. Never throws (beyond allocation).
void symmetrize_gradient(const Eigen::VectorXi& map, Eigen::MatrixXd& G);

}  // namespace shape
