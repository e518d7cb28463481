#pragma once
// Landmarks for a CAD set without keypoint annotations: the landmark table of an existing bundle carried
// over. Vertex ids mean the same point in two bundles exactly when both were converted to one topology,
// so the source's template faces must hash like the target's (faces_sha256: the source manifest's
// template.faces_sha256, or, for a bundle without a manifest such as GSNet's release, its mean shapes' faces).
//
// Confidence of each transferred landmark = the source's confidence × the agreement of the vertex's
// surroundings in the two sets. Source confidence: keypoints.json's where the source has one, else the
// table's votes of the landmark over the votes of all its listed candidates. Surroundings: on each set's
// average mesh (the mean of its meshes), the vertex position normalised by the bounding box (centre, then
// divided by the box's extent per axis) and the vertex normal (area-weighted). A landmark sits on the same
// part of both cars when the normalised positions agree and the normals point the same way:
//   agreement = max(0, cos(normal angle)) · exp(−|Δ normalised position| / 0.05)
// (0.05 of the box is about one vertex spacing of a 1352-vertex car: ~20 cm of a 4.5 m length).
//
// Surface points (kpts_mapping/surface_points.json, landmarks/surface_points.h) carry over exactly when the
// source has them: a point is a template face and barycentric weights, which mean the same point on every
// mesh of the topology, as the vertex ids do.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "libshape/landmarks/keypoint_semantics.h"
#include "libshape/landmarks/vote_landmarks.h"

namespace shape {

struct LandmarkTransfer {
  std::vector<std::vector<LandmarkCandidate>> table;  // the source's kpts_mapping, as read
  KeypointRecord record;  // source "transfer"; names from the source (or ApolloCar3D's); pairs re-derived
  std::vector<double> source_confidence, position_shift, normal_angle_deg, agreement;  // per keypoint
  std::string source_faces_sha256;
  std::string surface_points_json;  // the source's kpts_mapping/surface_points.json byte for byte; "" if none
};

// Average mesh of a bundle's mean shapes (merge_mean_car_shape/*.obj, averaged with equal weight), its faces.
// Throws shape::Error naming the folder when there is none or they disagree in vertex count.
void bundle_average_mesh(const std::filesystem::path& bundle, Eigen::MatrixXd& V, Eigen::MatrixXi& F);

// Transfers `source`'s table to the target set: `target_meshes` (each n × 3, one topology with faces
// `target_F`, metres), with the target template's `mirror` map (may be empty) for the flip pairs. Throws
// shape::Error naming the source when it has no kpts_mapping.npy (read_kpts_mapping's errors), its faces
// hash differs from target_F's, its vertex count differs, or its keypoints.json is invalid; naming the
// source's surface_points.json when it is not a SurfacePointsRecord, or is made for other vertex or face
// counts or another faces hash than target_F's, or its landmark_vertices differ from the table's landmarks.
LandmarkTransfer transfer_landmarks(const std::filesystem::path& source,
                                    const std::vector<Eigen::MatrixXd>& target_meshes,
                                    const Eigen::MatrixXi& target_F, const Eigen::VectorXi& mirror);

}  // namespace shape
