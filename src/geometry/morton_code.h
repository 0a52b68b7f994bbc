// polychrome — private: Morton codes for the bounding-volume trees (scribbles/surface_locator,
// descriptors/shape_diameter), which sort triangles along a Z-order curve of their centroids.
#pragma once

#include <cstdint>

namespace polychrome::detail {

/// x's low 21 bits moved to every third bit position (the interleaving of a 3D Morton code:
/// code = spread_bits(x) | spread_bits(y) << 1 | spread_bits(z) << 2).
inline std::uint64_t spread_bits(std::uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffULL;
  x = (x | x << 16) & 0x1f0000ff0000ffULL;
  x = (x | x << 8) & 0x100f00f00f00f00fULL;
  x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
  x = (x | x << 2) & 0x1249249249249249ULL;
  return x;
}

}  // namespace polychrome::detail
