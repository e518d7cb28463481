#pragma once
// Training views of the thin-part stages chosen where the silhouettes are thin or disagree. Thin parts lose
// IoU in a few directions (wings seen edge-on, docs/conversion.md "Thin parts", fourth round), which the
// schedule's uniform sphere of views visits only now and then:
// - hard-view mining: the training views whose hard silhouettes currently disagree most with their
//   targets are drawn at every step, the rest of each step's views as before;
// - horizon views: cameras at elevation 0 added to the views, edge-on to horizontal thin parts (wings,
//   tailplanes, spoilers, handlebars).
#include <vector>

#include "libshape/core/camera.h"

namespace shape {

struct ThinViewSelection {
  // Every hard_view_interval steps of each thin stage (from its first step) the rendered training views
  // are ranked by their hard-silhouette IoU at the stage's resolution; 0: off, every view drawn alike.
  int hard_view_interval = 0;
  // Of each step's views, round(hard_view_share × views per step) (at least 1 while on) are the worst
  // ranked, the others drawn as without mining. In (0, 1].
  double hard_view_share = 0.5;
  // This many horizon_cameras added to the thin stages' views (at the views' distance and angle); 0: none.
  int horizon_views = 0;
};

// Throws shape::Error when hard_view_interval < 0, hard_view_share is not in (0, 1], or horizon_views < 0.
void validate_thin_view_selection(const ThinViewSelection& options);

// The indices of the `count` smallest scores, smallest first, ties by the lower index (count is clamped
// to scores' size). Throws shape::Error when count < 0 or a score is NaN.
std::vector<int> hardest_views(const std::vector<double>& scores, int count);

// A step's views: all of `hard`, then those of `drawn` not in `hard`, in order, until `batch` views (or
// `drawn` runs out). Throws shape::Error when batch < hard's size.
std::vector<int> mix_views(const std::vector<int>& hard, const std::vector<int>& drawn, int batch);

// n look-at cameras (render/camera.h, look_at_camera) at elevation 0 and azimuths 360°·k/n, k = 0..n−1,
// at `distance` with half field of view viewing_angle_deg. For even n the set is mirror-symmetric about
// x = 0 (azimuth a and −a; 0 and 180 on the plane). Throws shape::Error when n < 1, or as look_at_camera.
std::vector<Camera> horizon_cameras(int n, double distance, double viewing_angle_deg);

}  // namespace shape
