#pragma once
// What happens to a CAD model between reading it and converting it (`shapekit deform`, `shapekit build`):
// clean-up (mesh/clean_cad.h), the canonical frame and units (mesh/canonical_frame.h) and, above a face
// budget, decimation (mesh/decimate_mesh.h). The conversion then sees one outer surface in metres in the
// bundle's frame; its output is in that frame too.
#include <filesystem>
#include <optional>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "libshape/mesh/canonical_frame.h"
#include "libshape/mesh/clean_cad.h"
#include "libshape/mesh/close_holes.h"
#include "libshape/mesh/decimate_mesh.h"

namespace shape {

struct PrepareOptions {
  FrameOptions frame;
  double weld_tolerance = 1e-6;  // × the bounding-box diagonal (clean_cad)
  long max_faces = 100000;       // decimate above this many faces after clean-up; 0: never
  int close_holes = 0;           // close boundary loops of up to this many corners (close_holes); 0: none
};

struct CadPreparation {
  CanonicalFrame frame;
  CleanReport clean;
  CloseHolesReport holes;   // zeros when close_holes is 0
  DecimateReport decimate;  // input_faces 0 when the model was under the budget
  double clean_seconds = 0, frame_seconds = 0, decimate_seconds = 0;  // CPU time of the calling thread
};

// The records' JSON forms: a preparation {"frame", "clean", "close_holes", "decimate", "cpu_seconds"} (the
// conversion record's "preparation", pipeline/records.h) and the options, flat (its "prepare", and what
// enters the conversion's cache key). from_json throws nlohmann's exceptions on a missing key or a wrong
// type, and shape::Error on a bad frame (canonical_frame.h).
void to_json(nlohmann::json& j, const CadPreparation& p);
void from_json(const nlohmann::json& j, CadPreparation& p);
void to_json(nlohmann::json& j, const PrepareOptions& o);
void from_json(const nlohmann::json& j, PrepareOptions& o);

// The smallest bounding-box extent, as a share of the largest, of a model prepare_cad accepts. A sheet, a
// decal or a 2-D drawing has no silhouette to fit from the side, and its conversion is a folded sheet.
constexpr double kMinThickness = 1e-3;

// Cleans V n×3, F m×3, closes holes when options.close_holes > 0, decimates to options.max_faces when above it, and maps the result to the canonical
// frame: outV (metres, canonical frame), outF overwritten. The frame is computed on the cleaned model
// before decimation, so applying it to the model as read (apply_frame) gives the frame the evaluation
// compares against. `what` (the file) is named in every error. Throws shape::Error as clean_cad,
// decimate_mesh and canonical_frame do, each message naming `what`, when max_faces is in [1, 3], when
// close_holes is negative or in [1, 2], and when the cleaned model is flat: its bounding box's smallest
// extent below kMinThickness × its largest.
CadPreparation prepare_cad(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const PrepareOptions& options,
                           const std::string& what, Eigen::MatrixXd& outV, Eigen::MatrixXi& outF);

// The frame a converted mesh is in, from the sidecar `shapekit deform` wrote beside it (<stem>.json, key
// "preparation"): empty when there is no sidecar or it predates the canonical frame (the mesh is then in its
// CAD's own frame). Throws shape::Error naming the sidecar when it is not valid JSON or its frame record is
// malformed (canonical_frame_from_json).
std::optional<CanonicalFrame> sidecar_frame(const std::filesystem::path& mesh);

}  // namespace shape
