// Flip pairs derived from the landmark table (landmarks/keypoint_semantics.h, derive_flip_pairs): exact
// mirror candidates pair up at zero cost with the mirror map and by reflection; the energy distance by hand
// on a case where a few far-off votes would pull the candidates' mean onto the wrong partner.
#include <random>

#include <gtest/gtest.h>

#include "libshape/core/error.h"
#include "libshape/landmarks/keypoint_semantics.h"
#include "libshape/template/load_template.h"
#include "libshape/template/mirror_map.h"

namespace {

using Candidates = std::vector<std::vector<shape::LandmarkCandidate>>;

TEST(FlipPairs, MirrorCandidatesPairUpWithTheMapAndByReflection) {
  Eigen::MatrixXd T;
  Eigen::MatrixXi F;
  shape::load_template("", T, F);
  const Eigen::VectorXi mirror = shape::mirror_map(T, F).vertex;
  ASSERT_EQ(mirror.size(), T.rows());
  // Three cars: the template scaled per axis (still mirror-symmetric about x = 0).
  std::vector<Eigen::MatrixXd> cars;
  for (const Eigen::Vector3d s :
       {Eigen::Vector3d(0.9, 0.7, 2.2), Eigen::Vector3d(1.0, 0.8, 2.5), Eigen::Vector3d(0.8, 0.75, 2.0)})
    cars.push_back(T * s.asDiagonal());
  // 33 right-side vertices (far from the plane, distinct) and their mirrors; keypoint k's partner is
  // 65 − k; every keypoint gets its vertex (3 votes) and a neighbour-free second candidate (1 vote), the
  // partner's the mirror images of the same two.
  std::mt19937_64 rng(3);
  std::vector<int> right;
  for (int v = 0; v < T.rows(); ++v)
    if (T(v, 0) > 0.2) right.push_back(v);
  std::shuffle(right.begin(), right.end(), rng);
  Candidates cand(66);
  for (int k = 0; k < 33; ++k) {
    const int a = right[2 * k], b = right[2 * k + 1];
    cand[k] = {{a, 3, 0}, {b, 1, 0}};
    cand[65 - k] = {{mirror(a), 3, 0}, {mirror(b), 1, 0}};
  }
  for (const bool with_map : {true, false}) {
    const shape::FlipPairs p = shape::derive_flip_pairs(cars, cand, with_map ? mirror : Eigen::VectorXi());
    EXPECT_EQ(p.method, with_map ? "mirror_map" : "reflection");
    for (int k = 0; k < 66; ++k) {
      EXPECT_EQ(p.partner[k], 65 - k) << k;
      EXPECT_NEAR(p.distance_mm[k], 0.0, 1e-6) << k;
      EXPECT_DOUBLE_EQ(p.agreement[k], 1.0) << k;
    }
  }
  // A keypoint without votes has no partner.
  cand[0] = {};
  EXPECT_EQ(shape::derive_flip_pairs(cars, cand, mirror).partner[0], -1);
}

TEST(FlipPairs, FarVotesDoNotDragAKeypointOntoTheWrongPartner) {
  // Points symmetric about x = 0, mirror map i <-> i ^ 1. Keypoint R (right): 4 votes at r = (1, 0, 0), 3
  // far ones at o = (1, 0, 1). L (left) sits at mirror(r); M (left) at the mirror image of R's vote mean,
  // (−1, 0, 3/7). By the means, R pairs with M at zero cost; by the distributions, with L:
  //   d(R, L) = E|P − δ_L| − E|P − P'|/2 = 3/7 − 12/49 = 9/49 = d(L, R),
  //   d(R, M) = 24/49 − 12/49 = 12/49 (P = R's mirrored votes; D = |r − o| = 1).
  Eigen::MatrixXd V(6, 3);
  V << 1, 0, 0, -1, 0, 0, 1, 0, 1, -1, 0, 1, 1, 0, 3.0 / 7, -1, 0, 3.0 / 7;
  Eigen::VectorXi mirror(6);
  mirror << 1, 0, 3, 2, 5, 4;
  const Candidates cand = {{{0, 4, 0}, {2, 3, 0}}, {{1, 5, 0}}, {{5, 5, 0}}};  // R, L, M
  for (const bool with_map : {true, false}) {
    const shape::FlipPairs p = shape::derive_flip_pairs({V}, cand, with_map ? mirror : Eigen::VectorXi());
    EXPECT_EQ(p.partner, (std::vector<int>{1, 0, 2}));
    EXPECT_NEAR(p.distance_mm[0], 1000.0 * 9 / 49, 1e-9);
    EXPECT_NEAR(p.distance_mm[2], 2000.0, 1e-9);  // M on itself: |mirror(m) − m| = 2
  }
}

TEST(FlipPairs, RejectsInconsistentInput) {
  const Eigen::MatrixXd V = Eigen::MatrixXd::Random(4, 3);
  const Candidates cand = {{{0, 1, 0}}, {{5, 1, 0}}};
  EXPECT_THROW(shape::derive_flip_pairs({}, cand, {}), shape::Error);
  EXPECT_THROW(shape::derive_flip_pairs({V}, cand, {}), shape::Error);  // vertex 5 of 4
  EXPECT_THROW(shape::derive_flip_pairs({V, Eigen::MatrixXd::Zero(3, 3)}, {{{0, 1, 0}}}, {}), shape::Error);
  EXPECT_THROW(shape::derive_flip_pairs({V}, {{{0, 1, 0}}}, Eigen::VectorXi::Zero(3)), shape::Error);
}

}  // namespace
