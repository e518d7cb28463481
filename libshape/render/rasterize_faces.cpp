#include "libshape/render/rasterize_faces.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "libshape/core/error.h"

namespace shape {
namespace {

// Boxes at least this many pixels wide are rasterized by row spans (measured: docs/conversion.md).
constexpr int kSpanMinWidth = 8;
constexpr float kInf = std::numeric_limits<float>::infinity();

// One face's screen-space set-up: what the per-pixel formula of pixel_depth needs.
struct FaceSetup {
  double x0, y0, x1, y1, x2, y2;
  double inv_area, iz0, iz1, iz2;
};

// Whether the centre (px, py) lies inside or on the face (barycentric weights sign-normalized, so both
// windings count), and its perspective-correct depth there. Both outputs of the rasterizer use this one
// formula, computed without branches: whether a pixel is in is unpredictable at a face's edges, and a
// mispredicted branch per pixel costs more than the arithmetic.
inline bool pixel_depth(const FaceSetup& s, double px, double py, float& depth) {
  const double w0 = ((s.x1 - px) * (s.y2 - py) - (s.x2 - px) * (s.y1 - py)) * s.inv_area;
  const double w1 = ((s.x2 - px) * (s.y0 - py) - (s.x0 - px) * (s.y2 - py)) * s.inv_area;
  const double w2 = 1.0 - w0 - w1;
  depth = static_cast<float>(1.0 / (w0 * s.iz0 + w1 * s.iz1 + w2 * s.iz2));
  return !(w0 < 0) & !(w1 < 0) & !(w2 < 0);
}

// Calls cover_row(f, setup, y, x_first, x_last) for every row y of every face f (in index order) that can
// hold a covered pixel centre, with a column range holding every covered pixel of that row. Faces with a
// vertex at depth ≤ near, or of zero or non-finite area, are skipped.
template <class CoverRow>
void for_each_face_row(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height, double near,
                       CoverRow&& cover_row) {
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int i0 = F(f, 0), i1 = F(f, 1), i2 = F(f, 2);
    if (std::min({i0, i1, i2}) < 0 || std::max({i0, i1, i2}) >= P.rows())
      throw Error("rasterize_faces: face " + std::to_string(f) + " has an index out of range");
    const double x0 = P(i0, 0), y0 = P(i0, 1), z0 = P(i0, 2);
    const double x1 = P(i1, 0), y1 = P(i1, 1), z1 = P(i1, 2);
    const double x2 = P(i2, 0), y2 = P(i2, 1), z2 = P(i2, 2);
    if (z0 <= near || z1 <= near || z2 <= near) continue;
    const double area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0);
    if (area == 0 || !std::isfinite(area)) continue;
    const int xmin = std::max(0, static_cast<int>(std::floor(std::min({x0, x1, x2}) - 0.5)));
    const int xmax = std::min(width - 1, static_cast<int>(std::ceil(std::max({x0, x1, x2}) - 0.5)));
    const int ymin = std::max(0, static_cast<int>(std::floor(std::min({y0, y1, y2}) - 0.5)));
    const int ymax = std::min(height - 1, static_cast<int>(std::ceil(std::max({y0, y1, y2}) - 0.5)));
    const double inv_area = 1.0 / area;
    const FaceSetup s{x0, y0, x1, y1, x2, y2, inv_area, 1.0 / z0, 1.0 / z1, 1.0 / z2};
    const int face = static_cast<int>(f);
    // Each weight is linear along a row, w_k(px) = a_k + b_k·px; the pixels where all three can be ≥ 0
    // form one span, found per row from the roots and widened by 2 pixels, and only the span is tested
    // with the exact per-pixel formula: the covered pixels are the same as over the whole box. An edge
    // whose slope is too small for its root to be accurate to a pixel (err ≈ 1e-12·(1 + M²)/|Δy|, M the
    // largest coordinate) does not narrow the span. Narrow boxes are tested whole: there the roots cost
    // more than the pixels they skip.
    if (xmax - xmin < kSpanMinWidth) {
      for (int y = ymin; y <= ymax; ++y) cover_row(face, s, y, xmin, xmax);
      continue;
    }
    const double m = std::max({std::abs(x0), std::abs(x1), std::abs(x2), std::abs(y0), std::abs(y1),
                               std::abs(y2), static_cast<double>(std::max(width, height))});
    const double min_dy = 1e-12 * (1 + m * m);
    const double dy[3] = {y2 - y1, y0 - y2, y1 - y0};  // w_k's slope is −dy[k] / area
    for (int y = ymin; y <= ymax; ++y) {
      const double py = y + 0.5;
      double lo = xmin, hi = xmax + 1;  // the span of px, pixel x covering [x, x + 1)
      const double w0_at0 = (x1 * (y2 - py) - x2 * (y1 - py)) * inv_area;
      const double w1_at0 = (x2 * (y0 - py) - x0 * (y2 - py)) * inv_area;
      const double at0[3] = {w0_at0, w1_at0, 1.0 - w0_at0 - w1_at0};
      for (int k = 0; k < 3; ++k) {
        if (!(std::abs(dy[k]) >= min_dy)) continue;
        const double slope = -dy[k] * inv_area, root = -at0[k] / slope;
        if (slope > 0)
          lo = std::max(lo, root);  // w_k ≥ 0 right of the root
        else
          hi = std::min(hi, root);
      }
      cover_row(face, s, y, std::max(xmin, static_cast<int>(std::max(-1e9, std::floor(lo - 0.5))) - 2),
                std::min(xmax, static_cast<int>(std::min(1e9, std::ceil(hi - 0.5))) + 2));
    }
  }
}

void check_size(int width, int height) {
  if (width < 1 || height < 1) throw Error("rasterize_faces: image size must be positive");
}

}  // namespace

std::size_t FaceBuffer::covered_count() const {
  return static_cast<std::size_t>(std::count_if(face.begin(), face.end(), [](int f) { return f >= 0; }));
}

FaceBuffer rasterize_faces(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height,
                           double near) {
  FaceBuffer buf;
  rasterize_faces(P, F, width, height, near, buf);
  return buf;
}

void rasterize_faces(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height, double near,
                     FaceBuffer& buf) {
  check_size(width, height);
  buf.width = width;
  buf.height = height;
  buf.face.assign(static_cast<size_t>(width) * height, -1);
  buf.depth.assign(static_cast<size_t>(width) * height, kInf);
  for_each_face_row(P, F, width, height, near,
                    [&](int f, const FaceSetup& s, int y, int x_first, int x_last) {
                      const double py = y + 0.5;
                      float* depth = buf.depth.data() + static_cast<size_t>(y) * width;
                      int* face = buf.face.data() + static_cast<size_t>(y) * width;
                      for (int x = x_first; x <= x_last; ++x) {
                        float d;
                        const bool nearer = pixel_depth(s, x + 0.5, py, d) & (d < depth[x]);
                        depth[x] = nearer ? d : depth[x];
                        face[x] = nearer ? f : face[x];
                      }
                    });
}

void rasterize_coverage(const Eigen::MatrixXd& P, const Eigen::MatrixXi& F, int width, int height,
                        double near, std::vector<double>& mask) {
  check_size(width, height);
  mask.assign(static_cast<size_t>(width) * height, 0.0);
  // rasterize_faces covers a pixel once some face is in there at a depth below the buffer's, which starts
  // at +inf and only decreases: so exactly where some face is in at a depth below +inf.
  for_each_face_row(P, F, width, height, near, [&](int, const FaceSetup& s, int y, int x_first, int x_last) {
    const double py = y + 0.5;
    double* row = mask.data() + static_cast<size_t>(y) * width;
    for (int x = x_first; x <= x_last; ++x) {
      float d;
      const bool in = pixel_depth(s, x + 0.5, py, d) & (d < kInf);
      row[x] = in ? 1.0 : row[x];
    }
  });
}

}  // namespace shape
