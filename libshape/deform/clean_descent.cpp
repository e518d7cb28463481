#include "libshape/deform/clean_descent.h"

#include <cmath>
#include <numeric>
#include <vector>

#include "libshape/core/error.h"
#include "libshape/deform/adam.h"
#include "libshape/deform/defect_region.h"
#include "libshape/template/mirror_map.h"

namespace shape {

namespace {

// The vertices of the faces of (X, F) flipped against templV or in a self-intersecting pair, with repeats.
std::vector<int> defective_vertices(const Eigen::MatrixXd& X, const Eigen::MatrixXi& F,
                                    const Eigen::MatrixXd& templV) {
  std::vector<int> out;
  for (int f : find_defects(X, F, templV).faces())
    for (int k = 0; k < 3; ++k) out.push_back(F(f, k));
  return out;
}

}  // namespace

CleanDescentResult clean_descent(const Eigen::MatrixXd& V0, const Eigen::MatrixXi& F,
                                 const Eigen::MatrixXd& templV, const Eigen::VectorXi& mirror,
                                 const CleanDescentOptions& o, const ObjectiveGradient& objective,
                                 Eigen::MatrixXd& V) {
  const Eigen::Index n = V0.rows();
  if (V0.cols() != 3 || templV.rows() != n || templV.cols() != 3 || !V0.allFinite() || !templV.allFinite())
    throw Error("clean_descent: the mesh and the template must be n×3 and finite");
  if (F.cols() != 3 || F.rows() == 0 || F.minCoeff() < 0 || F.maxCoeff() >= n)
    throw Error("clean_descent: faces must be m×3 with indices in [0, n)");
  const bool symmetric = mirror.size() > 0;
  if (symmetric && (mirror.size() != n || mirror.minCoeff() < 0 || mirror.maxCoeff() >= n))
    throw Error("clean_descent: the mirror map must be empty or have n entries in [0, n)");
  if (o.steps < 0 || !(o.lr > 0) || !std::isfinite(o.lr) || !(o.beta1 >= 0 && o.beta1 < 1) ||
      !(o.beta2 >= 0 && o.beta2 < 1))
    throw Error("clean_descent: steps must be ≥ 0, lr positive and finite, β in [0, 1)");
  if (!defective_vertices(V0, F, templV).empty())
    throw Error("clean_descent: the mesh is not clean (flipped faces or self-intersecting pairs)");

  CleanDescentResult r;
  V = V0;
  Adam adam(o.beta1, o.beta2);
  Eigen::MatrixXd G, prev;
  std::vector<char> undone(n);
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  for (int it = 0; it <= o.steps; ++it) {
    const double loss = objective(V, G);
    if (it == 0) r.loss_before = loss;
    if (!std::isfinite(loss) || G.rows() != n || G.cols() != 3 || !G.allFinite()) break;
    r.loss_after = loss;
    if (it == o.steps) break;
    symmetrize_gradient(mirror, G);
    prev = V;
    adam.step(V, G, o.lr);
    write_mirror_images(mirror, all, V);
    std::fill(undone.begin(), undone.end(), 0);
    for (std::vector<int> bad = defective_vertices(V, F, templV); !bad.empty();
         bad = defective_vertices(V, F, templV)) {
      int more = 0;
      for (int v : bad) {
        const int image = symmetric ? mirror[v] : v;
        if (undone[v] || undone[image]) continue;
        undone[v] = undone[image] = 1;
        V.row(v) = prev.row(v);
        V.row(image) = prev.row(image);
        ++more;
      }
      r.undone += more;
      if (more == 0) {  // cannot happen while the counters are deterministic; the whole step undone
        V = prev;
        break;
      }
    }
    ++r.steps;
  }
  return r;
}

}  // namespace shape
