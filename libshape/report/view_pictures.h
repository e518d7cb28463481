#pragma once
// Pictures of where a conversion loses silhouette IoU (`shapekit eval --view-pictures`): the evaluation's
// worst views of a converted mesh against its CAD model, side by side, each pixel coloured by which of
// the two covers it, so that a missing part, a bridged gap or a sheet drawn too thick is seen at once
// instead of guessed from the per-view shares.
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "libshape/eval/evaluate_conversion.h"
#include "libshape/eval/evaluate_set.h"
#include "libshape/report/image.h"

namespace shape {

// The colours of the pictures: the pixels of both meshes, of the converted mesh only (false positives: too
// fat there), of the CAD only (false negatives: parts missing), of neither, the captions and the gaps
// between views.
constexpr Rgb kViewBoth{170, 170, 170}, kViewMeshOnly{220, 40, 40}, kViewCadOnly{40, 90, 230},
    kViewNeither{255, 255, 255}, kViewCaption{0, 0, 0}, kViewGap{90, 90, 90};

// The largest picture drawn, in pixels (about 200 MB of RGB): more views or a higher resolution is refused
// rather than allocated.
constexpr double kMaxViewPicturePixels = 64.0 * 1024 * 1024;

// Throws shape::Error (one line) when a picture of `views` views at `resolution`² would exceed
// kMaxViewPicturePixels, so that a caller can refuse it before any work. Never throws otherwise.
void check_view_picture_size(int views, int resolution);

// V (n×3), F (m×3): the converted mesh; cadV, cadF: its CAD model, in the same frame (as evaluate_pairs
// reads them: eval/evaluate_set.h, read_evaluated_pair); views: the per-view records evaluate_conversion
// gave for these meshes with `options`. Returns one row of the `count` views of lowest IoU (ties: the
// lower view index first; fewer when there are fewer views), worst first, each options.resolution² as the
// evaluation rasterized it (the same cameras, eval/evaluate_conversion.h cameras_around) but turned by 180°
// so that a model in the canonical frame (mesh/canonical_frame.h: the ground at +y, which is the cameras'
// up) stands on its wheels, captioned with the view's index, azimuth, elevation and IoU, 4 dark grey
// pixels between views.
// Throws shape::Error when count < 1, views is empty, a view's index is outside [0, options.views), the
// picture would exceed kMaxViewPicturePixels, or as validate_eval_options, cad_framing and
// silhouette_pixels do.
Image worst_views_picture(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixXd& cadV,
                          const Eigen::MatrixXi& cadF, const EvalOptions& options,
                          const std::vector<ViewIoU>& views, int count);

// For each evaluated car of `cars` (evaluate_pairs with per_view, the same scale and options), in order:
// reads its pair again (read_evaluated_pair) and writes worst_views_picture(…, count) to dir/<name>.png,
// atomically, replacing a picture of that name as `eval --json` replaces its file. Cars that failed are
// skipped. Returns the paths written. Throws shape::Error when an evaluated car has no per-view records,
// or as read_evaluated_pair, worst_views_picture and write_png do (naming the file).
std::vector<std::filesystem::path> write_worst_view_pictures(const std::vector<CarEvaluation>& cars,
                                                             double scale, const EvalOptions& options,
                                                             const std::filesystem::path& dir, int count);

}  // namespace shape
