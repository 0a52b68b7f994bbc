// polychrome — propagation weights: how edge similarities become the k_ij of Eq. (3)-(4).
#pragma once

#include <vector>

#include "polychrome/topology.h"

namespace polychrome {

/// How similarities become propagation weights k_ij (Eq. 4 and its measured variants).
enum class WeightMode {
  Literal,  ///< Eq. 4 as printed: k_ij ∝ exp(s_ij² / 2σ_i²), σ_i the 1-ring std-dev of s
  Global,   ///< exp(−((1 − s_ij)/c)²), c = scale × median(1 − s) over the mesh (symmetric)
};

/// A geometric factor multiplied into symmetric weights (normalized to median 1).
enum class GeometricWeight {
  None,           ///< similarity only
  Cotan,          ///< × max(cot α + cot β, 0) — the P1 stiffness of the surface
  InverseLength,  ///< × 1 / |p_i − p_j|
};

/// What the full method does where its penalized weights (Eq. 8) would cut a region off from the
/// rest of its mesh component. Either way every weight ends at least at the floor (min_weight).
enum class CutOffRegions {
  /// Only the floor: the region's edges to the outside keep their penalized weights, lifted to
  /// min_weight × the local scale (measured better on the PSB dev and sweep sets: README, "Robustness").
  Floor,
  /// The edges bounding such a region take their unpenalized weight (the same formula and scale
  /// with s of Eq. 2 in place of ŝ of Eq. 8, same geometric factor), then the floor.
  UnpenalizedFallback,
};

struct WeightOptions {
  WeightMode mode = WeightMode::Global;
  double global_scale = 3.0;     ///< Global: c = global_scale × median(1 − s) (docs/algorithm.md)
  /// Global: w = exp(−((1 − s)/c)^power). 2 is a Gaussian; 1.5 (heavier tails) scores better on
  /// the PSB dev set (README, "Quality").
  double global_power = 1.5;
  /// Global: every weight is at least min_weight (in (0, 1)) × the largest weight at either of
  /// its endpoints, and × the median weight of the mesh. This keeps each vertex joined to every
  /// other vertex of its mesh component through weights that hold in floating point beside the
  /// others in their rows, whatever the penalties and the geometric factor do, so the
  /// propagation matrix is positive definite by construction: a region enclosed by valleys
  /// without a stroke inside takes the colors around it instead of being cut off. An absolute
  /// floor of 1e-12 (before) was zero in floating point beside weights near 1.
  double min_weight = 1e-6;
  /// Global, full method: see CutOffRegions.
  CutOffRegions cut_off_regions = CutOffRegions::Floor;
  /// UnpenalizedFallback: an edge cuts when its penalized weight is below island_cutoff × the
  /// local scale (the largest penalized weight at either endpoint, at least the median). The
  /// regions such edges separate from the largest part of their mesh component are the cut-off
  /// regions. In (0, 1). At 1e-3 a cutting edge carries under 0.1% of the largest weight in its
  /// endpoints' rows, so what the region takes from outside is set by a few such edges; it is a
  /// thousand times the floor, so the fallback acts before the floor would (1e-4 and 1e-2 were
  /// measured too: README, "Robustness").
  double island_cutoff = 1e-3;
  double sigma_floor = 0.0;      ///< Literal: σ_i ← max(σ_i, sigma_floor); 0 = the paper
  /// The factor the Colorizer multiplies in (propagation_weights() takes its values). Cotan scores
  /// best on the PSB dev set (README, "Quality").
  GeometricWeight geometric = GeometricWeight::Cotan;
  /// The geometric factor enters as (g / median g)^power. 2 scores best on the PSB dev set
  /// (README, "Quality"): the cotangent factor squared strengthens the mesh's own resolution
  /// against the similarity's.
  double geometric_power = 2.0;
};

/// The weights of one propagation system.
struct PropagationWeights {
  bool symmetric = true;
  /// symmetric: #E w_ij > 0 of topo.edges (the system is the weighted graph Laplacian).
  std::vector<double> edge;
  /// non-symmetric: one k_ij per one-ring entry (aligned with topo.ring_vertex, CSR by
  /// topo.ring_offset); Σ_j k_ij = 1 on every vertex with neighbours.
  std::vector<double> ring;
};

/// Eq. 4 as printed: for vertex i with neighbours N(i), σ_i = population std-dev of {s_ij},
/// a_j = s_ij² / 2σ_i², k_ij = exp(a_j − max a) / Σ exp(a − max a) (the max-subtraction keeps
/// e^5000 from overflowing). σ_i < 1e-8 (all neighbours alike) gives uniform weights.
/// #ring entries, non-symmetric (k_ij ≠ k_ji).
std::vector<double> literal_weights(const Topology& topo, const std::vector<double>& similarity,
                                    double sigma_floor = 0.0);

/// The symmetric global form w_ij = exp(−((1 − s_ij)/c)²) with c = scale × median(1 − s) of
/// `scale_similarity` (the same s, or the unpenalized one). When that median is 0 (most edges
/// have s = 1: flat CAD faces), c comes from the median of the positive 1 − s; when every s = 1,
/// all weights are 1. Floored at min_weight × the median weight (min_weight 0: no floor). #E entries.
std::vector<double> global_weights(const std::vector<double>& similarity, const std::vector<double>& scale_similarity,
                                   double scale, double min_weight, double power = 2.0);

/// The weights for `mode`: similarity is s (Eq. 2) or ŝ (Eq. 8), #E; geometric (#E, optional)
/// multiplies symmetric weights after normalization to median 1 (pass {} for none); the result
/// is floored at options.min_weight × max(the largest weight at either endpoint, the median).
/// `unpenalized` (#E, optional): the full method's s beside its ŝ; with
/// options.cut_off_regions == UnpenalizedFallback the edges bounding the regions that
/// cut_off_regions() finds take the weight of s instead of ŝ (same c, same geometric factor)
/// before the floor. Symmetric results are all > 0.
/// Throws InputError on size mismatch, similarities that are not finite, or min_weight or
/// island_cutoff outside (0, 1).
PropagationWeights propagation_weights(const Topology& topo, const std::vector<double>& similarity,
                                       const WeightOptions& options, const std::vector<double>& scale_similarity = {},
                                       const std::vector<double>& geometric = {},
                                       const std::vector<double>& unpenalized = {});

/// The regions that the weights w (#E, ≥ 0) cut off: the components of the graph of edges with
/// w_e ≥ cutoff × max(the largest w at either endpoint, the median w), except in each component
/// of the mesh the one with the most vertices (on a tie, the one with the lowest vertex). Per
/// vertex: the region's id (≥ 0; vertices of one region share it) in a cut-off region, else −1.
/// The edges bounding a region are those whose endpoints have different values.
std::vector<int> cut_off_regions(const Topology& topo, const std::vector<double>& w, double cutoff);

}  // namespace polychrome
