// polychrome — the diffusion distance between two spin images (Ling & Okada 2006; Eq. 1,
// docs/algorithm.md §3).
#pragma once

#include <array>
#include <vector>

#include "polychrome/descriptors/spin_descriptors.h"

namespace polychrome {

/// The layers of the pyramid of an 8×8 histogram: 64 + 16 + 4 + 1 values.
inline constexpr int kPyramidSize = 85;
using DiffusionPyramid = std::array<float, kPyramidSize>;

/// Eq. (1): D(h_i, h_j) = Σ_{l=0..L} ‖d_l‖₁ with d_0 = h_i − h_j and
/// d_l = [d_{l−1} ∗ φ(σ)]↓2, σ = 0.5, L = 3 (layers 8×8, 4×4, 2×2, 1×1). φ is the 3×3 sampled
/// Gaussian, the outer product of [g, 1−2g, g] with g = e^{−2}/(1+2e^{−2}) ≈ 0.1065
/// ([0.1065, 0.7870, 0.1065]); at the borders the kernel is truncated and renormalized by the
/// weight inside the grid. ↓2 sums each 2×2 block (it neither averages nor drops samples).
/// A metric (L1 of a linear map that is injective through layer 0). Computed directly.
double diffusion_distance(const SpinImage& a, const SpinImage& b);

/// The same layers applied to one histogram: [h (64), layer 1 (16), layer 2 (4), layer 3 (1)].
/// Every step is linear, so D(h_i, h_j) = ‖pyramid(h_i) − pyramid(h_j)‖₁ (the 85-value
/// speed-up of docs/algorithm.md §3).
DiffusionPyramid diffusion_pyramid(const SpinImage& h);
/// #V pyramids (TBB-parallel).
std::vector<DiffusionPyramid> diffusion_pyramids(const std::vector<SpinImage>& descriptors);

/// ‖a − b‖₁ over the 85 values = D of the two histograms the pyramids came from.
double pyramid_distance(const DiffusionPyramid& a, const DiffusionPyramid& b);

}  // namespace polychrome
