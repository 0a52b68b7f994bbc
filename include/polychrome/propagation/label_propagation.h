// polychrome — the color propagation of Sec. 3.2: Levin et al.'s constrained system, solved
// once per label (docs/algorithm.md §5).
//
// For every free vertex i the residual of Eq. (3) is set to zero, x_i − Σ_j k_ij x_j = 0, and
// every constrained vertex keeps its value (identity row). One indicator per label is
// propagated (K right-hand sides): P_k(v) is the probability that a random walk from v with
// step probabilities k_ij is first absorbed at a scribble of label k, so every P row is a
// convex combination, Σ_k P_k = 1, and colors Σ_k P_k·color_k stay inside the scribble colors'
// hull. Because the system is linear and the indicator rows sum to 1, these colors are exactly
// those of solving the Y, U and V channels separately (Levin's formulation).
//
// Symmetric weights (w_ij = w_ji, k_ij = w_ij / Σ_j w_ij): the free rows times Σ_j w_ij give the
// SPD system L_ff x_f = −L_fc x_c of the weighted graph Laplacian (random walker). It is kept at
// full size — constrained rows (and vertices in components without a scribble) are identity
// rows — so the nonzero pattern never changes: analyzed once (CHOLMOD, in the constructor),
// factorized numerically per constraint set (supernodal LLᵀ, numerics/sparse_cholesky); when only a few constraints
// change, the new solution comes from the previous factorization by a small capacitance system.
// Non-symmetric weights (Eq. 4 literal): the reduced free system (I − K_ff) x_f = K_fc x_c is
// factorized with UMFPACK for every constraint set.
//
// Symmetric systems are positive definite by construction: weights below 1e-8 × the largest
// weight at either endpoint count as 0, components of the remaining edges without a scribble are excluded, so every
// free row is joined to a constrained one through weights that hold in floating point (an
// irreducibly diagonally dominant M-matrix). propagation_weights() floors its weights at
// WeightOptions::min_weight × that scale, far above it, so no edge of a mesh is lost. The
// incremental paths (capacitance update, refactorization, rebase, prefactor) all factorize this
// same matrix or fall back to it.
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "polychrome/propagation/weights.h"
#include "polychrome/topology.h"

namespace polychrome {

enum class FillOrdering {
  Auto,   ///< CHOLMOD's default choice (AMD, METIS when AMD fills badly)
  Amd,    ///< approximate minimum degree: fast analysis, more fill
  Metis,  ///< nested dissection: slower analysis, fewer factorization flops on meshes (README, "Speed")
  Given,  ///< PropagationOptions::permutation (e.g. a saved ordering(): skips the ordering step)
  /// PropagationOptions::permutation postordered by the analysis (e.g. a geometric nested
  /// dissection: the Colorizer's order above ColorizerOptions::geometric_ordering_vertices);
  /// ordering() returns the postordered one.
  Suggested,
};

struct PropagationOptions {
  FillOrdering ordering = FillOrdering::Metis;
  std::vector<int> permutation;  ///< FillOrdering::Given, Suggested: #V fill-reducing order (a permutation of 0..#V−1)
  /// From this many vertices on, FillOrdering::Metis calls METIS itself with cheaper settings
  /// (numerics/metis_ordering: one refinement pass instead of 10, random matching, no 2-hop
  /// matching or compression, 40% imbalance) instead of through CHOLMOD with METIS's defaults: at
  /// 3.2M vertices 14% less CPU for a factor of the same size. Another order gives the same
  /// colors to rounding (4e-11 at 400K against CHOLMOD's METIS; README, "Orderings at 6.4M").
  /// INT_MAX: never; 0: at every size.
  int fast_metis_vertices = 1000000;
  /// Solve from the last factorization (capacitance updates, see label_propagation.cpp) while
  /// at most this many vertices differ from its constraints (added, removed or relabeled);
  /// beyond it the matrix is refactorized.
  int max_incremental_rows = 600;
  /// ... and while its estimated flops stay below this many numeric factorizations' flops (an
  /// update's cost per flop is lower than a factorization's; see the bench's add/remove columns).
  double max_incremental_cost = 4.0;
  bool incremental = true;  ///< false: every solve refactorizes
  /// A change beyond what an update can take (max_incremental_rows, max_incremental_cost) is
  /// answered at once by an approximate solve — an update applying a spread-out subset of at most
  /// 200 of the changed constraints, the strokes' own vertices exact — and marked approximate;
  /// rebase() then refactorizes and caches the exact result, which the same solve() returns
  /// next. Off by default, so batch callers (`colorize`, the library's Colorizer::colorize, Python)
  /// always get the exact result; the server's interactive session turns it on (its idle thread
  /// runs rebase() and publishes the exact colors). false: such a solve refactorizes at once.
  bool approximate_large_updates = false;
  /// An incremental solve is accepted when every free row's residual, relative to the row's
  /// Σ_j w_ij, is below this; else the matrix is refactorized.
  double incremental_tolerance = 1e-9;
  /// Reachability threshold for non-symmetric weights: k_ij below it count as 0 when finding
  /// the vertices whose walk can reach a scribble.
  double literal_zero = 1e-14;
};

/// What a solve returns.
struct LabelProbabilities {
  int num_labels = 0;
  /// #V × K, row-major: P_k(v). Rows of uncolored vertices are 0; constrained rows are exact
  /// indicators.
  std::vector<double> p;
  /// #V: 0 where no scribble is reachable (a component without scribble; for non-symmetric
  /// weights also closed loops of the walk).
  std::vector<char> colored;
  int uncolored = 0;
  bool incremental = false;   ///< solved from the previous factorization (or a cached result)
  /// An approximate answer to a change too large for an update (PropagationOptions::
  /// approximate_large_updates): rebase() computes the exact one, the next solve() returns it.
  bool approximate = false;
  int changed_rows = 0;       ///< constraints changed since the factorization, or #V after a refactorization
  double factor_seconds = 0;  ///< numerical factorization or update
  double solve_seconds = 0;   ///< triangular solves
};

/// A saved numeric factorization of the propagation system (LabelPropagator::prefactor_values).
struct PrefactorValues {
  const double* values = nullptr;
  size_t count = 0, supernodes = 0;
  /// Instead of values: writes the count values into the memory it is given, the factor's own
  /// (Colorizer::load_preprocessed reads them from the file straight into it: at 6.4M faces the
  /// factor is 1.7 GiB, never resident twice). Not called when the sizes do not fit the analysis.
  std::function<void(double*)> fill;
};

/// The propagation system of one mesh and one set of weights; solves for constraint sets.
/// Not thread-safe (one caller at a time).
class LabelPropagator {
 public:
  /// num_vertices = #V of the mesh topo was built from. Throws InputError on weights that do
  /// not match topo, are negative or not finite.
  LabelPropagator(const Topology& topo, int num_vertices, PropagationWeights weights,
                  const PropagationOptions& options = {});
  ~LabelPropagator();
  LabelPropagator(LabelPropagator&&) noexcept;
  LabelPropagator& operator=(LabelPropagator&&) noexcept;

  /// vertices: constrained vertex ids (unique; any order), labels: their label in 0..K−1.
  /// Throws InputError on bad ids/labels, SolverError when the system cannot be solved: Eq. 4
  /// literal weights can make it singular; for symmetric weights it is an internal error.
  LabelProbabilities solve(const std::vector<int>& vertices, const std::vector<int>& labels, int num_labels);
  /// The same with a stable id per label (label_ids[k] names column k; unique): a label keeps its
  /// id from one solve to the next even when the column order changes, so that incremental
  /// solves can relate the columns (the Colorizer uses one id per color).
  LabelProbabilities solve(const std::vector<int>& vertices, const std::vector<int>& labels,
                           const std::vector<int>& label_ids);

  /// The same solve as an update of the current factorization only (solve()'s capacitance system:
  /// the cost of an added or removed stroke), leaving the propagator as it was — its factorization,
  /// its cached results and what rebase() would factorize — for a look at another constraint set
  /// (e.g. the last one without a stroke: correction_strokes.h). Returns false, `out` untouched,
  /// when no exact update gives it: no factorization yet, non-symmetric weights, incremental off,
  /// a newly scribbled component, or a change beyond max_incremental_rows / max_incremental_cost.
  /// Throws InputError as solve() does.
  bool solve_update(const std::vector<int>& vertices, const std::vector<int>& labels,
                    const std::vector<int>& label_ids, LabelProbabilities* out);

  /// Factorizes now, before any constraint is known, a base system (one anchor vertex per
  /// component, under the label id kPrefactorLabelId): the first solve() is then an update of
  /// it (capacitance system, as for an added stroke) instead of a numeric factorization (the
  /// bench prints both; README, "Speed, measured"). Does nothing for
  /// non-symmetric weights or incremental = false. Returns the seconds it took. set_weights()
  /// drops it.
  ///
  /// saved: the values prefactor_values() gave for the same mesh, weights and ordering (a
  /// preprocessing cache): taken as the factorization instead of computing it (when their sizes
  /// match this analysis; else it is computed).
  double prefactor(const PrefactorValues& saved = {});
  /// The factor prefactor() computed while it is still the current one (no solve since), for a
  /// cache; empty (count 0) otherwise. Points into the propagator: valid until its next solve.
  PrefactorValues prefactor_values() const;
  static constexpr int kPrefactorLabelId = 2147483647;  ///< the base system's label id (INT_MAX; any id works, even a caller's)

  /// An update's cost grows with the constraints changed since the last factorization. When the
  /// last solve was an update, rebase() factorizes at its constraints so that the next update
  /// starts from them (one numeric factorization): for idle time, e.g.
  /// while the user draws the next stroke. Returns the seconds it took (0: nothing to do).
  double rebase();
  /// The last solve was approximate and rebase() has not yet computed its exact result.
  bool exact_pending() const;

  /// New weights on the same mesh (e.g. another method, new feature lines): keeps the symbolic
  /// analysis, drops the factorization and cached results.
  void set_weights(PropagationWeights weights);

  const PropagationWeights& weights() const;
  double analyze_seconds() const;  ///< the symbolic analysis done in the constructor
  /// The fill-reducing order the analysis chose (#V; empty for non-symmetric weights), for
  /// FillOrdering::Given.
  std::vector<int> ordering() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace polychrome
