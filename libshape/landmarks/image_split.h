#pragma once
// The fixed held-out split of annotated images: part = lowest bit of SplitMix64(image id). A whole image
// falls on one side, so cars of one street scene (same camera, same lighting, often the same annotator)
// never appear on both sides; the hash makes the split independent of file order and reproducible anywhere.
#include <cstdint>

namespace shape {

// SplitMix64's finaliser (Steele, Lea, Flood 2014) of `x`.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// 0 (part "a") or 1 (part "b") for an image id. Never throws.
inline int image_split_part(long long image_id) {
  return static_cast<int>(splitmix64(static_cast<std::uint64_t>(image_id)) & 1u);
}

}  // namespace shape
