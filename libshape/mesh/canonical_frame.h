#pragma once
// The canonical frame every converted mesh and every bundle is in, and the transform that takes a foreign
// CAD model there.
//
// Canonical frame (ApolloCar3D's own, measured on its 79 CAD files): metres; x the car's width; y its
// height with the ground at +y and the roof at −y (the camera convention, y pointing down); z its length
// with the front at +z. The origin is the CAD's own (pose annotations such as ApolloCar3D's refer to it)
// unless `center` is asked for, which puts the bounding box's centre there in height and length and the
// CAD's sagittal plane (mesh/sagittal_plane.h) there in width: x = 0 is then the model's mirror plane,
// which a one-sided part does not move as it moves the box's centre. A CAD point p maps to
//     canonical = scale · rotation · p + translation,
// rotation a proper rotation (det +1) that permutes and flips axes, so a model is never mirrored.
//
// What the user states wins; what is not stated is detected and the record says so per axis:
//  - up (towards the roof): stated with --up, else detect_up() from where the ground contact is; when its
//    margin is below 0.05 ("ambiguous": no wheels, or a shape the criterion does not fit) the up that keeps
//    the rotation nearest the identity, i.e. the CAD's own axes as far as the length axis allows;
//  - front: stated with --front, else the CAD's positive direction along its length axis is kept (a CAD
//    set's front/back cannot be told from geometry reliably: the record says "assumed");
//  - length axis: the --front axis when stated; else, of the two axes that are not up, the one the CAD is
//    not mirror-symmetric across when it is mirror-symmetric across the other (the width: a vehicle is its
//    own mirror image left to right, not front to back; an aircraft's wingspan may be its longest
//    extent), measured about the best plane across each axis (mesh/sagittal_plane.h,
//    mirror_planes_across: robust mirror distance at most 0.0025 × the size and at most 10 % of the surface
//    without a mirror image within 1 % of the size; "symmetry" in the record where this overrides the
//    extent); where both or neither are, the longest bounding-box extent among the axes that are not up.
//    A detected up is detected again with the length axis the symmetry rule chose and kept as first found
//    when the second answer is on another axis;
//  - scale: --unit (m, cm, mm, in, ft) or --length L (the length extent becomes L metres), else the CAD is
//    taken to be in metres ("assumed").
#include <array>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace shape {

// An axis direction of the CAD's own frame, "+x" ... "-z".
struct AxisDirection {
  int axis = 0;  // 0, 1, 2 for x, y, z
  int sign = 1;  // +1 or −1
  std::string str() const;
  Eigen::Vector3d vector() const;
  bool operator==(const AxisDirection& o) const { return axis == o.axis && sign == o.sign; }
};

// Parses "+x", "-x", "x" (= "+x"), ..., case-insensitive. `what` names the argument or file in the error.
// Throws shape::Error "<what>: bad axis '<text>' (expected +x, -x, +y, -y, +z or -z)".
AxisDirection parse_axis(const std::string& text, const std::string& what);

// Metres per unit for "m", "cm", "mm", "in", "ft". Throws shape::Error naming `what` and the unit otherwise.
double unit_to_metres(const std::string& unit, const std::string& what);

// What the user states about a CAD set. Empty strings and length 0: not stated.
struct FrameOptions {
  std::string up;       // the CAD's up direction, e.g. "+z"
  std::string front;    // the CAD's front direction, e.g. "-x"
  std::string unit;     // m, cm, mm, in, ft
  double length = 0;    // metres of the length extent; exclusive with unit
  bool center = false;  // move the origin to the box's centre in y and z, the sagittal plane in x (else
                        // the translation is zero)
};

// Validates the options. Throws shape::Error naming `what` (the file or the command) on a bad axis or unit,
// up and front on the same axis, a length that is not positive and finite, or both unit and length.
void check_frame_options(const FrameOptions& options, const std::string& what);

// Ground-contact scores of the four candidate down directions (the two axes other than the length axis,
// both signs), in the order +a, −a, +b, −b with a < b. A slab at the far end of the direction — 5 % of the
// model's extent along it, deepened to hold at least 2 % of the surface — holds what touches the ground:
// for a wheeled vehicle the bottoms of the wheels, two separate clusters near the two ends of the length
// axis with nothing in between, covering little of the length, and split evenly left and right across the
// third axis (vehicles are mirror-symmetric in their width). The roof's slab is one central patch; a side's
// slab (mirrors, the wheels' outer faces, a flank) is continuous or sits on one half of the height.
//   score = balance(front/rear halves) · balance(halves across) · (1 − share in the middle fifth of the
//           length) · (1 − covered fraction of 32 length bins),  balance(h) = 2·min(h, all − h)/all,
// on 20000 area-uniform surface samples; 0 for an empty slab. Measured margins: docs/conversion.md.
struct UpDetection {
  AxisDirection up;                           // opposite of the best-scoring down direction
  std::array<double, 4> scores{};             // as above, each in [0, 1]
  std::array<AxisDirection, 4> candidates{};  // the down direction of each score
  double margin = 0;  // best score − second best (a small margin means low confidence)
};

// Detects the up direction of (V, F) given its length axis (0–2). Deterministic (fixed sampling seed).
// Throws shape::Error naming `what` when the mesh has no area or length_axis is out of range.
UpDetection detect_up(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, int length_axis,
                      const std::string& what);

// The applied transform and where each part of it came from: its one record (sidecar JSON, manifest).
struct CanonicalFrame {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  double scale = 1.0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  std::string up = "-y", front = "+z";   // the CAD's own up and front directions
  std::string up_source = "stated";      // "stated", "detected" or "ambiguous" (see above)
  std::string front_source = "stated";   // "stated" or "assumed" (the CAD's + length direction kept)
  std::string length_source = "stated";  // "stated" (the --front axis), "detected" (longest extent) or
                                         // "symmetry" (the mirror-symmetry rule, against the extent)
  std::string unit = "m";                // the unit applied, or "length" when --length set the scale
  std::string scale_source = "assumed";  // "stated" (--unit or --length) or "assumed" (metres)
  std::array<double, 4> up_scores{};     // detect_up's scores when up was detected, else zeros
  double up_margin = 0;                  // detect_up's margin when up was detected
  // The mirror-symmetry rule's figures (SagittalPlane::asymmetry and far_share about the best plane
  // across each CAD axis) for the two horizontal axes when the length axis was not stated; −1 elsewhere.
  std::array<double, 3> mirror_asymmetry{-1, -1, -1};
  std::array<double, 3> mirror_far_share{-1, -1, -1};
  bool identity_rotation() const { return rotation == Eigen::Matrix3d::Identity(); }
};

// The record's JSON form (keys: the field names, and "convention", the formula in words). from_json throws
// shape::Error on a missing or malformed field, or a rotation that is not orthonormal; mirror_asymmetry and
// mirror_far_share may be absent (records written before 0.7), read as −1.
void to_json(nlohmann::json& j, const CanonicalFrame& frame);
void from_json(const nlohmann::json& j, CanonicalFrame& frame);
// from_json, its error naming `what` (the file).
CanonicalFrame canonical_frame_from_json(const nlohmann::json& j, const std::string& what);

// Computes the transform of one CAD model (V n×3, F m×3 in its own frame and unit) from the options.
// Throws shape::Error naming `what` on bad options (check_frame_options), an empty mesh or one of zero
// extent along the length axis, and with `center` when no face has positive area (sagittal_plane).
CanonicalFrame canonical_frame(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                               const FrameOptions& options, const std::string& what);

// out = scale · rotation · V + translation, row by row (out n×3; V and out may be the same matrix).
void apply_frame(const CanonicalFrame& frame, const Eigen::MatrixXd& V, Eigen::MatrixXd& out);

// One line for stderr: what was stated, detected or assumed, e.g.
// "up -y (detected, margin 0.71), front +z (assumed: front/back is ambiguous), scale 1 (assumed metres)".
std::string describe(const CanonicalFrame& frame);

}  // namespace shape
