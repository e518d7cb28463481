#pragma once
// Hard (exact, non-differentiable) rasterization of a triangle soup into a face-id and depth buffer: the
// CAD silhouettes that conversion fits, the evaluation's silhouettes and visible-surface tests, and the
// landmark step's visibility test all come from here.
#include <vector>

#include <Eigen/Core>

namespace shape {

struct FaceBuffer {
  int width = 0, height = 0;
  std::vector<int> face;     // row-major, −1 where no face covers the pixel centre
  std::vector<float> depth;  // camera depth of the nearest face, +inf where empty

  int face_at(int x, int y) const { return face[static_cast<size_t>(y) * width + x]; }
  bool covered(int x, int y) const { return face_at(x, y) >= 0; }
  std::size_t covered_count() const;
};

// Rasterizes faces F of points P (n×3: pixel x, pixel y, camera depth; e.g. from project_to_pixels) into a
// width×height buffer. A pixel is covered when its centre (x+0.5, y+0.5) lies inside or on a triangle of
// either winding; depth is interpolated perspective-correctly (1/z linear in screen space) and the nearest
// face wins, ties to the lower face index. Faces with a vertex at depth ≤ `near` are skipped.
// Throws shape::Error when width or height < 1 or an index is out of range.
FaceBuffer rasterize_faces(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height,
                           double near = 1e-6);
// The same into `buf` (overwritten), reusing its storage: callers that render many views of the same size
// (mesh/outer_surface.h) allocate and page in the buffers once instead of once per view.
void rasterize_faces(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height, double near,
                     FaceBuffer& buf);

// The coverage of that rasterization alone, without its depth and face buffers: mask (width·height,
// row-major, overwritten) is 1 where rasterize_faces(P, F, width, height, near) covers the pixel and 0
// elsewhere, exactly. The silhouettes conversion fits come from here. Throws as rasterize_faces.
void rasterize_coverage(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height,
                        double near, std::vector<double>& mask);

}  // namespace shape
