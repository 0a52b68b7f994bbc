// polychrome — which strokes corrected something: leave-one-out over the strokes of labels drawn
// more than once. A stroke of label L that shares a region of L with another stroke of L is a
// correction when the solve without it labels most of its own vertices as another label (the
// user drew it where the result was wrong) while the region it lies in stands without it (most
// of the region keeps L: the stroke extended a region, it did not hold one). A part drawn in
// several strokes is none: the demo camel's body (4 strokes of one color: without any one the
// others still label its vertices L), its head (a stroke on either side: without either, half
// the head takes the neck's label), its legs (one stroke each, regions of their own).
// Stateless and order-free (no drawing order needed), so every caller holding the solve and a
// way to solve without a stroke (Colorizer::correction_strokes: an update of the propagator's
// factorization) gets the same flags. The border cut keeps the borders corrections made
// (RefinementOptions::keep_corrections, label_refinement.h).
#pragma once

#include <functional>
#include <vector>

#include "polychrome/propagation/label_propagation.h"
#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/topology.h"

namespace polychrome {

/// The strokes of `constraints`: connected groups of a label's constrained vertices (two vertices
/// at most two mesh edges apart are in one group). Per vertex (#V = num_vertices), its group's
/// root vertex (−1: not constrained).
std::vector<int> stroke_groups(int num_vertices, const Topology& topo, const Constraints& constraints);

struct CorrectionOptions {
  /// A candidate stroke is a correction when the solve without it labels more than this share of
  /// its vertices (by their leading probability) as another label, or leaves them uncolored.
  double share = 0.5;
  /// Candidates are only the strokes that share a region of their label with another stroke of it
  /// (regions: connected vertices whose leading label, as propagated with every stroke, is L). A
  /// stroke in a region of its own (the demo camel's legs: one stroke of one color each, the body
  /// between them) is no correction, even though without it its part would take another label:
  /// it drew a part, it did not correct one. false: every stroke of a label drawn more than once.
  bool shared_region = true;
  /// ... and only when the region it lies in stands without it: the solve without it still gives
  /// more than this share of the region's other vertices its label (a region the stroke extended
  /// where the solve had another label, not one it holds). Strokes that each hold their own side
  /// of a part are none (the demo camel's head, one stroke on either side: without either, its
  /// side takes the neck's label and the head keeps about half). 0: every needed candidate.
  double stands = 0.6;
};

/// The solve of the constraints without one stroke: `vertices` and `labels` are the constraints
/// with that stroke's vertices left out, the label columns those of the full solve. Fills `out`
/// and returns true, or returns false when it cannot (that stroke then is no correction).
using SolveWithout =
    std::function<bool(const std::vector<int>& vertices, const std::vector<int>& labels, LabelProbabilities* out)>;

/// Per constrained vertex of `constraints` (an index into its `vertices`): 1 where the vertex's
/// stroke (stroke_groups) is a correction, else 0. `lp`: the solve of `constraints` (#V rows).
/// One solve_without call per candidate stroke; none when no label has two strokes. Throws
/// InputError on constraints that do not match lp.
std::vector<char> correction_strokes(const Topology& topo, const Constraints& constraints, const LabelProbabilities& lp,
                                     const SolveWithout& solve_without, const CorrectionOptions& options = {});

}  // namespace polychrome
