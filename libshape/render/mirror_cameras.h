#pragma once
// Cameras and the left-right mirror x ↦ −x (the width axis of the CAD frame, docs/foundation.md): the camera
// mirrored about the plane x = 0, training sets made of mirrored pairs, and the pairing of a given set.
//
// Why: a mesh that is mirror-symmetric about x = 0 (vertex i at mirror(V_m(i)), faces mirroring onto faces)
// seen from mirror_camera(c) gives c's image flipped left-right, so with mirrored camera pairs only one
// camera of each pair needs rendering (deform/deform_objective.h, docs/conversion.md).
#include <vector>

#include "libshape/render/camera.h"

namespace shape {

// The camera mirrored about x = 0: eye (−x, y, z), and rows right ↦ −mirror(right), up ↦ mirror(up),
// forward ↦ mirror(forward), so it is the look-at frame look_at_camera builds from the mirrored eye (same
// handedness, up stays up), and mirror(p) lands where c sees p with the image flipped left-right (pixel
// column j ↔ W − 1 − j; same depth). Exact: only signs change. Never throws.
Camera mirror_camera(const Camera& c);

// n cameras at `distance` looking at the origin in mirrored pairs: cameras 2k and 2k + 1 are mirror images
// (mirror_camera), and for odd n the last one is at (0, 0, distance), on the plane x = 0 (its own mirror image).
// The first camera of each pair lies on the half-sphere x > 0, on an equal-area lattice there: heights
// y_k = 1 − 2(k + ½)/m, azimuths around y spread by the golden ratio over (−90°, 90°) (rotated by `phase`
// in [0, 1)), m = n/2 pairs. Deterministic. Throws shape::Error as sphere_cameras does.
std::vector<Camera> mirror_paired_sphere_cameras(int n, double distance, double viewing_angle_deg = 30.0,
                                                 double phase = 0.0);

// For each camera its mirror partner in the same set: j when mirror_camera(cameras[i]) equals cameras[j]
// within `tolerance` × the eye's distance (eye and rows of R; the focal length equal), i itself for a camera
// on the plane x = 0 that is its own image, −1 when the set holds no image. Partners are matched one to one
// (the first unused match in order). Never throws.
std::vector<int> mirror_camera_partners(const std::vector<Camera>& cameras, double tolerance = 1e-9);

}  // namespace shape
