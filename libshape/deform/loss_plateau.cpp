#include "libshape/deform/loss_plateau.h"

#include <cmath>
#include <numeric>

#include "libshape/core/error.h"

namespace shape {

bool loss_plateaued(const std::vector<double>& losses, int window, double min_gain) {
  if (window < 0 || !(min_gain >= 0) || !std::isfinite(min_gain))
    throw Error("loss_plateaued: window must be ≥ 0 and min_gain finite and ≥ 0");
  const size_t w = static_cast<size_t>(window), n = losses.size();
  if (w == 0 || n < 2 * w) return false;
  const double last = std::accumulate(losses.end() - w, losses.end(), 0.0);
  const double before = std::accumulate(losses.end() - 2 * w, losses.end() - w, 0.0);
  return before - last < min_gain * before;
}

}  // namespace shape
