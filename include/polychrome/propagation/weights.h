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

struct WeightOptions {
  WeightMode mode = WeightMode::Global;
  double global_scale = 3.0;     ///< Global: c = global_scale × median(1 − s) (notes §9: 3)
  /// Global: w = exp(−((1 − s)/c)^power). 2 is the Gaussian of notes §9; 1.5 (heavier tails)
  /// measured best on the PSB dev set (full 0.916 → 0.919, basic 0.899 → 0.908).
  double global_power = 1.5;
  double min_weight = 1e-12;     ///< Global: weights are floored here (keeps the mesh connected)
  double sigma_floor = 0.0;      ///< Literal: σ_i ← max(σ_i, sigma_floor); 0 = the paper
  /// The factor the Colorizer multiplies in (propagation_weights() takes its values). Cotan
  /// measured best on the PSB dev set (basic 0.889 → 0.899, full 0.895 → 0.907).
  GeometricWeight geometric = GeometricWeight::Cotan;
  /// The geometric factor enters as (g / median g)^power. 2 measured best on the PSB dev set (full
  /// 0.9197 → 0.9208 at 1, 1.25 0.9200, 1.5 0.9203, 3 0.9185): the cotangent factor squared
  /// strengthens the mesh's own resolution against the similarity's.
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
/// e^5000 from overflowing; notes §5). σ_i < 1e-8 (all neighbours alike) gives uniform weights.
/// #ring entries, non-symmetric (k_ij ≠ k_ji).
std::vector<double> literal_weights(const Topology& topo, const std::vector<double>& similarity,
                                    double sigma_floor = 0.0);

/// The symmetric global form w_ij = exp(−((1 − s_ij)/c)²) with c = scale × median(1 − s) of
/// `scale_similarity` (the same s, or the unpenalized one: notes §9). When that median is 0
/// (most edges have s = 1: flat CAD faces), c comes from the median of the positive 1 − s; when
/// every s = 1, all weights are 1. Floored at min_weight. #E entries.
std::vector<double> global_weights(const std::vector<double>& similarity, const std::vector<double>& scale_similarity,
                                   double scale, double min_weight, double power = 2.0);

/// The weights for `mode`: similarity is s (Eq. 2) or ŝ (Eq. 8), #E; geometric (#E, optional)
/// multiplies symmetric weights after normalization to median 1 (pass {} for none).
/// Throws InputError on size mismatch or similarities that are not finite.
PropagationWeights propagation_weights(const Topology& topo, const std::vector<double>& similarity,
                                       const WeightOptions& options, const std::vector<double>& scale_similarity = {},
                                       const std::vector<double>& geometric = {});

}  // namespace polychrome
