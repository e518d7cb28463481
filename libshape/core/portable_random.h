#pragma once
// Random draws computed from a std::mt19937_64's raw output only, so that a seed gives the same result
// (synthetic sets, k-means seeding, surface samples) with every standard library
// (std::uniform_real_distribution and std::normal_distribution are implementation-defined).
#include <cmath>
#include <random>

namespace shape {

// Uniform in [lo, hi).
inline double portable_uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// Uniform integer in [lo, hi] (the modulo bias is negligible for the small ranges used here).
inline int portable_uniform_int(std::mt19937_64& rng, int lo, int hi) {
  return lo + static_cast<int>(rng() % static_cast<unsigned long long>(hi - lo + 1));
}

// Standard normal (Box-Muller, one draw per call).
inline double portable_normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - portable_uniform(rng, 0, 1);  // (0, 1]: log stays finite
  const double u2 = portable_uniform(rng, 0, 1);
  return std::sqrt(-2 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace shape
