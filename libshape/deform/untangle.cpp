#include "libshape/deform/untangle.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <vector>

#include <Eigen/Geometry>

#include "libshape/core/error.h"
#include "libshape/deform/adam.h"
#include "libshape/deform/defect_region.h"
#include "libshape/deform/orientation_barrier.h"
#include "libshape/template/mirror_map.h"

namespace shape {

namespace {

// Area-weighted vertex normals of (X, F), unnormalized.
Eigen::MatrixXd vertex_normals(const Eigen::MatrixXd& X, const Eigen::MatrixXi& F) {
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(X.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector3d a = X.row(F(f, 0)), b = X.row(F(f, 1)), c = X.row(F(f, 2));
    const Eigen::RowVector3d n = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n;
  }
  return N;
}

// One Jacobi umbrella pass: each vertex of `moved` goes the fraction t of the way to its neighbours' mean
// (tangential: that vector less its component along N's row), the rest stay; mirror pairs then written
// back as exact images about x = 0.
Eigen::MatrixXd umbrella_pass(const Eigen::MatrixXd& X, const std::vector<std::vector<int>>& nbr,
                              const std::vector<int>& moved, double t, const Eigen::MatrixXd* N,
                              const Eigen::VectorXi& mirror) {
  Eigen::MatrixXd next = X;
  for (int v : moved) {
    Eigen::RowVector3d u = Eigen::RowVector3d::Zero();
    for (int w : nbr[v]) u += X.row(w);
    u = u / static_cast<double>(nbr[v].size()) - X.row(v);
    if (N) {
      const double nn = N->row(v).squaredNorm();
      if (nn > 0) u -= (u.dot(N->row(v)) / nn) * N->row(v);
    }
    next.row(v) = X.row(v) + t * u;
  }
  write_mirror_images(mirror, moved, next);
  return next;
}

// Adam on the orientation barrier, moving only the vertices of `moved` (mirror images kept exact), with
// learning rate lr, until fewer defects than `d` are left and no more self-intersections (checked every
// 10 steps), or `steps` ran out. Returns whether it succeeded, with `next` and `e` the accepted mesh and
// its defects.
bool barrier_descent(const Eigen::MatrixXd& X, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV,
                     const OrientationBarrier& barrier, const std::vector<int>& moved,
                     const Eigen::VectorXi& mirror, double lr, int steps, const Defects& d,
                     Eigen::MatrixXd& next, Defects& e) {
  Eigen::MatrixXd Y = X, G(X.rows(), 3), g = Eigen::MatrixXd::Zero(X.rows(), 3);
  Adam adam(0.9, 0.999);
  for (int it = 1; it <= steps; ++it) {
    G.setZero();
    barrier.accumulate(Y, 1.0, &G);
    for (int v : moved) g.row(v) = G.row(v);
    adam.step(Y, g, lr);
    write_mirror_images(mirror, moved, Y);
    if (it % 10 == 0) {
      Defects c = find_defects(Y, F, templV);
      if (c.count() < d.count() && c.pairs.size() <= d.pairs.size()) {
        next = std::move(Y), e = std::move(c);
        return true;
      }
    }
  }
  return false;
}

}  // namespace

UntangleResult untangle(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& templV,
                        const Eigen::VectorXi& mirror, const UntangleOptions& o, Eigen::MatrixXd& out) {
  const Eigen::Index n = V.rows();
  if (V.cols() != 3 || !V.allFinite() || templV.rows() != n || templV.cols() != 3 || !templV.allFinite())
    throw Error("untangle: V and templV must both be n×3 and finite");
  if (F.cols() != 3 || (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= n)))
    throw Error("untangle: F must be m×3 with indices into V");
  if (mirror.size() != 0 && (mirror.size() != n || mirror.minCoeff() < 0 || mirror.maxCoeff() >= n))
    throw Error("untangle: mirror must be empty or one entry in [0, n) per vertex");
  if (o.rounds < 0 || o.ring < 0 || o.barrier_steps < 0 || !(o.barrier_margin >= 0 && o.barrier_margin < 1) ||
      !(o.min_step > 0 && o.min_step <= 1) || !(o.step > 0 && o.step <= 1))
    throw Error(
        "untangle: need rounds, ring, barrier_steps ≥ 0, barrier_margin in [0, 1), min_step and step in (0, "
        "1]");
  const std::vector<std::vector<int>> nbr = edge_neighbours(F, n);
  std::vector<double> fractions;
  for (double t = o.min_step; t < 1; t *= 2) fractions.push_back(t);
  fractions.push_back(1.0);

  double h = 0;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) h += (V.row(F(f, k)) - V.row(F(f, (k + 1) % 3))).norm();
  h /= std::max<double>(1, 3.0 * static_cast<double>(F.rows()));
  const OrientationBarrier barrier(templV, F, o.barrier_margin, 1e-3 * h * h);
  out = V;
  UntangleResult r;
  Defects d = find_defects(out, F, templV);
  r.self_intersections_before = static_cast<int>(d.pairs.size());
  r.flipped_before = static_cast<int>(d.flipped.size());
  std::vector<char> offending(F.rows(), 0);
  for (int round = 0; d.count() > 0 && round < o.rounds; ++round) {
    const std::vector<int> faces = d.faces();
    for (int f : faces) offending[f] = 1;
    const std::vector<int> moved = defect_region(F, faces, nbr, o.ring + r.stalls, mirror);
    // The smallest move that removes a defect: the barrier before the umbrella, tangential before full,
    // short before long.
    bool accepted = false;
    if (!d.flipped.empty()) {
      Eigen::MatrixXd next;
      Defects e;
      for (double lr : {0.01, 0.03, 0.1})  // × the mean edge length
        if (barrier_descent(out, F, templV, barrier, moved, mirror, lr * h, o.barrier_steps, d, next, e)) {
          out = std::move(next), d = std::move(e), accepted = true;
          break;
        }
    }
    if (!accepted) {
      const Eigen::MatrixXd N = vertex_normals(out, F);
      for (const Eigen::MatrixXd* normals : {&N, static_cast<const Eigen::MatrixXd*>(nullptr)}) {
        for (double t : fractions) {
          Eigen::MatrixXd next = umbrella_pass(out, nbr, moved, t, normals, mirror);
          Defects e = find_defects(next, F, templV);
          if (e.count() < d.count()) {
            out = std::move(next), d = std::move(e), accepted = true;
            break;
          }
        }
        if (accepted) break;
      }
    }
    if (!accepted) {
      ++r.stalls;
      out = umbrella_pass(out, nbr, moved, o.step, nullptr, mirror);
      d = find_defects(out, F, templV);
    }
    ++r.rounds;
  }
  for (int f : d.flipped) offending[f] = 1;
  for (const auto& p : d.pairs) offending[p[0]] = offending[p[1]] = 1;
  r.self_intersections = static_cast<int>(d.pairs.size());
  r.flipped = static_cast<int>(d.flipped.size());
  r.faces = static_cast<int>(std::count(offending.begin(), offending.end(), 1));
  const VertexMoves moves = vertex_moves(V, out);
  r.moved_vertices = moves.moved;
  r.max_displacement = moves.max_distance;
  return r;
}

std::string describe_repair(const UntangleResult& r) {
  if (r.self_intersections_before == 0 && r.flipped_before == 0) return "";
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "final repair: %d flipped faces, %d self-intersecting pairs -> %d, %d (%d faces, %d vertices "
                "moved, at most %.4f m, %d rounds)",
                r.flipped_before, r.self_intersections_before, r.flipped, r.self_intersections, r.faces,
                r.moved_vertices, r.max_displacement, r.rounds);
  return buf;
}

std::string untangle_warning(const UntangleResult& r) {
  if (r.clean()) return "";
  return "WARNING: the embedding is NOT clean: " + std::to_string(r.flipped) + " flipped faces, " +
         std::to_string(r.self_intersections) + " self-intersecting pairs left after the final repair";
}

}  // namespace shape
