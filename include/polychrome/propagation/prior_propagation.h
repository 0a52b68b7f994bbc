// polychrome — the random walker with prior models (Grady, "Multilabel random walker image
// segmentation using prior models", CVPR 2005): besides the strokes, every vertex is pulled
// towards the labels whose stroke looks like it. For each label k the propagated values minimize
//
//   Σ_ij w_ij (x_i − x_j)² + γ Σ_v Σ_q λ_q(v) (x_k(v) − [q = k])²,
//
// i.e. for the free vertices (L + γ Λ) x_k = γ λ_k (+ the strokes' Dirichlet terms), Λ =
// diag(Σ_q λ_q), λ_q(v) the likelihood of v's features under label q's model (a Gaussian kernel
// density of the features at the label's samples: its strokes' vertices). One matrix for every
// label (one factorization, K right-hand sides); its rows still sum to 1 (Σ_k x_k = 1 solves the
// sum of the K systems) and, an M-matrix with nonnegative right-hand sides, the values stay in
// [0, 1]. A far end of a long region that looks like its own stroke is won without a path: the
// harmonic values' distance bias (README, "Quality, measured").
//
// Not in the server's incremental session: Λ depends on the strokes, so each stroke set is a new
// factorization (the CLI path, Colorizer::solve, only).
#pragma once

#include <vector>

#include "polychrome/propagation/label_propagation.h"
#include "polychrome/topology.h"

namespace polychrome {

struct PriorOptions {
  /// γ in units of the mean vertex degree Σ_j w_ij of the weights (the prior's pull beside the
  /// edges'); 0: off. ≥ 0. PSB with the other defaults here: 0.003 dev 0.9470 → 0.9553, sweep
  /// 0.9231 → 0.9315 (0.0015-0.005: dev 0.9540-0.9559, sweep 0.9294-0.9315; README, "Quality,
  /// measured"); off by default (a factorization per solve, not in the server's incremental session).
  double strength = 0.0;
  /// Instead of strength (when > 0): γ = mean degree / (reach² #V), the prior's screening length
  /// (sqrt(mean degree / γ) edges) reach × sqrt(#V) edges, about that fraction of the mesh's
  /// extent whatever its resolution (Colorizer only).
  double reach = 0.0;
  /// The kernel's width, in standard deviations of each feature over the mesh. > 0.
  double bandwidth = 0.25;
  /// Weight of log shape diameter (shape_diameter.h) among the features (0: not used): its
  /// kernel width is bandwidth / sqrt(weight).
  double sdf_weight = 1.0;
  /// Weight of the mean curvature times the shape diameter (dimensionless: a cylinder's is 1/2
  /// up to the SDF's cone) among the features (0: not used), as sdf_weight.
  double curvature_weight = 1.0;
  /// Besides the strokes' vertices, the vertices whose leading harmonic value (the solve without
  /// the prior) is at least this are samples of their label's model; 0 (or > 1): strokes only.
  double confident = 0.9;
  /// λ_q(v) divided by max_q λ_q(v) (every vertex pulled as hard, by how its labels compare),
  /// instead of the kernel densities themselves (a vertex unlike every stroke pulled little).
  bool normalize = false;
  /// > 0: each vertex's likelihoods multiplied by min(1, 2 (1 − its leading harmonic value))^gate:
  /// the vertices the harmonic values are sure of pulled less (0: every vertex as its likelihoods say).
  double gate = 1.0;
  /// > 0: a vertex is pulled only towards its this many leading labels of the harmonic values
  /// (the others' likelihoods there 0: a part is not given to a far label it merely looks like);
  /// 0: towards every label.
  int leading = 3;
};

/// Kernel densities of the features at each label's samples: λ_q(v) = mean over label q's
/// samples s of exp(−Σ_d (f_d(v) − f_d(s))² / (2 h_d² σ_d²)), σ_d feature d's standard deviation
/// over the vertices (a constant feature is dropped), h_d = bandwidths[d]. Evaluated on a grid of 64
/// bins per feature (the histogram of the samples blurred by the separable Gaussian,
/// multilinear interpolation), so the cost is linear in #V whatever the samples. features: D ≤ 3
/// arrays of #V values; samples[q]: vertex ids (a label without samples gets 0 everywhere).
/// Returns #V × K, row-major. Throws InputError on sizes that do not match, D > 3, non-finite
/// values, a bandwidth ≤ 0 or one per feature missing.
std::vector<double> label_likelihoods(const std::vector<std::vector<double>>& features,
                                      const std::vector<std::vector<int>>& samples,
                                      const std::vector<double>& bandwidths);

/// The values above for the constraints (vertices, labels in 0..K−1, K = num_labels) on the graph
/// of topo with symmetric edge weights (#E; those of a LabelPropagator: weights().edge), the prior
/// likelihood (#V × K, ≥ 0) and γ = strength × the mean degree. Vertices in components (over the
/// edges with w > 0) without a constraint are uncolored, as in LabelPropagator. ordering: a
/// fill-reducing order of the graph (LabelPropagator::ordering()), or empty (METIS). strength 0
/// gives the harmonic values. Throws InputError on bad sizes, ids or values.
LabelProbabilities propagate_with_priors(const Topology& topo, int num_vertices, const std::vector<double>& edge_weight,
                                         const std::vector<int>& vertices, const std::vector<int>& labels,
                                         int num_labels, const std::vector<double>& likelihood, double strength,
                                         const std::vector<int>& ordering = {});

}  // namespace polychrome
