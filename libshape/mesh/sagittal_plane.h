#pragma once
// The CAD's sagittal plane: the plane x = c of the canonical frame (mesh/canonical_frame.h, x the width)
// about which the model is most nearly its own mirror image, and how far from a mirror image it is there.
// Symmetric conversion (deform/deform_to_template.h) mirrors about this plane instead of the bounding box's
// centre, which a one-sided part (a single exhaust, a mirror folded out on one side, a ladder) moves off the
// body's own plane.
//
// Method: `samples` area-uniform points p on the surface (mesh/sample_surface.h, fixed seed); for a plane
// x = c each is mirrored, p' = (2c − p.x, p.y, p.z), and its distance to the surface taken (CGAL AABB tree,
// mesh/closest_point_tree.h). The plane's score is a robust mean: the mean of the smallest `keep` share of
// those distances, so the samples of a one-sided part, whose mirror images land in the air, are left out
// rather than dragging the plane towards them. c is scanned on `scan_steps` points over the box centre ±
// `search` × the width, scored on the first `scan_samples` samples only (a random subset: the samples are
// independent draws; the scan only has to find the bracket, and it is most of the queries), then refined by
// golden-section search in the bracket around the best point to `tolerance` × the width on all samples.
//
// Only a translation along x: the canonical frame has already fixed the axes (up detected from the ground
// contact or stated, the length axis from the box or stated), so the plane's normal is the frame's x axis
// by construction, and turning the plane would turn the converted car against the pose annotations that
// refer to the CAD's frame. A yaw of the CAD within its own frame is measured, not corrected (`shapekit
// sagittal --yaw-scan`): on the 79 ApolloCar3D cars 77 are most symmetric at yaw 0 on a 0.5° grid over
// ±2°, 2 at ±0.5° (docs/conversion.md, "The sagittal plane").
//
// Asymmetry figures (at the plane found, and at the box centre for comparison), relative to the model's
// size (its longest bounding-box extent, the conversion's unit length):
//   asymmetry     = robust mean distance / size;
//   far_share     = share of samples whose mirror image is farther than far_threshold × size from the
//                   surface: the part of the surface that has no mirror partner (one-sided parts).
#include <array>
#include <cstdint>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace shape {

struct SagittalPlaneOptions {
  int samples = 2000;
  std::uint64_t seed = 0;
  double keep = 0.9;            // share of the smallest distances the robust mean is taken over, (0, 1]
  double search = 0.15;         // half range of the scan, × the width, [0, 1]; 0: the box centre itself
  int scan_steps = 41;          // points of the coarse scan (odd: the box centre is one), ≥ 3
  int scan_samples = 400;       // samples the scan scores on (at most `samples`), ≥ 1
  double tolerance = 1e-4;      // refinement stops when the bracket is below this × the width, > 0
  double far_threshold = 0.01;  // × size: a mirrored sample farther than this counts as unpaired, > 0
};

struct SagittalPlane {
  double offset = 0;             // c: the plane x = c (metres, the input's frame)
  double box_center = 0;         // the bounding box's centre in x (metres)
  double size = 0;               // longest bounding-box extent (metres): the unit of the relative figures
  double distance = 0;           // robust mean mirror distance at c (metres)
  double asymmetry = 0;          // distance / size
  double far_share = 0;          // share of samples farther than far_threshold × size at c, [0, 1]
  double far_threshold = 0;      // that threshold (metres)
  double box_asymmetry = 0;      // asymmetry at the box centre (equal to asymmetry when c is the box centre)
  bool at_search_limit = false;  // the best scan point was an end of the range (the optimum may lie beyond)
};
// Keys: the field names.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SagittalPlane, offset, box_center, size, distance, asymmetry, far_share,
                                   far_threshold, box_asymmetry, at_search_limit)

// Finds the sagittal plane of the mesh V n×3, F m×3 (a soup is fine; faces of zero area are ignored) in
// the canonical frame, as described above. Deterministic for given inputs and options (the queries run in
// parallel with OpenMP when called outside a parallel region; each distance is computed alone and the
// statistic sorts them, so the thread count does not change the result). `what` (the file) is named in
// every error.
// A model flat in x (zero width) is its own mirror image about its plane: offset = box_center.
// Throws shape::Error naming `what` when V is not n×3 or F not m×3, a coordinate is not finite, an index
// is out of range, no face has positive area, or an option is out of range (samples < 1, keep outside (0, 1], search outside [0, 1], scan_steps < 3, scan_samples < 1,
// tolerance or far_threshold not > 0 and finite).
SagittalPlane sagittal_plane(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                             const SagittalPlaneOptions& options, const std::string& what);

// The same figures for the given plane x = c (no search; offset = c, at_search_limit false), e.g. the
// bounding box's centre. Throws as sagittal_plane does, and when c is not finite.
SagittalPlane sagittal_plane_at(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, double c,
                                const SagittalPlaneOptions& options, const std::string& what);

// The same figures across each CAD axis k with axes[k] set, about the best of `scan_steps` planes
// perpendicular to it over the box centre ± `search` × the extent along k, scored on the first
// `scan_samples` samples (no refinement; one tree and one sample set for all axes; offset the plane,
// box_center the box's centre along k, box_asymmetry at it); the entries of the other axes are
// default-constructed. For the canonical frame's choice of the width axis (mesh/canonical_frame.h),
// before any axis is the width: a one-sided part that moves the box does not make the width look
// asymmetric. Throws as sagittal_plane does.
std::array<SagittalPlane, 3> mirror_planes_across(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                                                  const std::array<bool, 3>& axes,
                                                  const SagittalPlaneOptions& options,
                                                  const std::string& what);

// What is reported to the user (the conversion's log): a far share above kNotableFarShare (more than 5 %
// of the surface has no mirror image within far_threshold, e.g. a large one-sided part), or a plane more
// than kNotableOffset × size from the box's centre (a one-sided part moved the box; about 1 cm on a car).
// None of the 79 ApolloCar3D cars has the first, 2 have the second (docs/conversion.md, "The sagittal
// plane").
constexpr double kNotableFarShare = 0.05;
constexpr double kNotableOffset = 0.002;

// One line for the log when p is notable as above, e.g. "asymmetric CAD: mirror plane x = 0.012 m, 0.034 m
// from the box centre; 7.2 % of the surface has no mirror image within 0.045 m; robust mirror distance
// 0.0031 m"; empty otherwise.
std::string asymmetry_warning(const SagittalPlane& p);

}  // namespace shape
