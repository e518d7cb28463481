#pragma once
// Early stopping of a conversion stage (DeformOptions::plateau_window): whether a noisy loss sequence has
// stopped falling. Each step of the conversion scores a different subset of views, so single steps are
// not compared; the means of two consecutive windows are.
#include <vector>

namespace shape {

// losses: one value per step so far (any length). True when window > 0, at least 2·window values are
// given and the mean of the last `window` is not below the mean of the `window` before it by at least
// min_gain times that earlier mean: (before − last) < min_gain · before, sums over the two windows.
// False otherwise (window 0: never). Throws shape::Error when window < 0 or min_gain is negative or not
// finite.
bool loss_plateaued(const std::vector<double>& losses, int window, double min_gain);

}  // namespace shape
