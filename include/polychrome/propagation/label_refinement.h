// polychrome — snapping the face labels to the best nearby border ("fuzzy, then cut": Katz &
// Tal 2003). The propagated values leave a fuzzy band where two labels are close; inside it,
// a minimum cut between the faces sure of either label, with cheap cuts along concave creases
// and short edges, decides the border.
#pragma once

#include <array>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/propagation/concavity_weights.h"
#include "polychrome/propagation/correction_strokes.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/topology.h"

namespace polychrome {

/// On by default since its band is bounded (reach): full method, PSB dev 0.9214 → 0.9236, sweep
/// 0.9007 → 0.9033 (reach 0.1: 0.9239 / 0.9039; unbounded: dev 0.9257, sweep 0.9044, but with
/// dot-sized strokes, two points on a sphere, the margin marks most of the mesh fuzzy and the cut
/// shrank one label to a small circle around its stroke, the minimum cut's shrinking bias).
/// Without the data term (data = 0, the pure cut) dev fell to 0.9141: whole table legs and
/// fingers flipped where the band was wide and a thin place was cheaper to cut.
struct RefinementOptions {
  bool enabled = true;
  /// A face is fuzzy where the mean propagated values of its two leading labels differ by less
  /// than this (they sum to at most 1, so 0.5 = 0.25 against 0.75; 0.3 measured worse).
  double band = 0.5;
  /// Cutting the dual edge across mesh edge e costs |e| · exp(−strength · d_e / mean d), d the
  /// concavity distance of concavity_weights.h (concave creases are cheap to cut).
  ConcavityOptions crease = [] {
    ConcavityOptions c;
    c.strength = 3.0;
    return c;
  }();
  /// Each fuzzy face also pays data · |P_a − P_b| · (its area / the mean face area) mean cut costs
  /// for taking the label it leans away from (0: the cut alone decides, as in Katz & Tal).
  double data = 0.2;
  /// The band is also bounded in distance: only faces within reach × sqrt(the mesh's area) of
  /// the propagated border (along the faces' centroids) are fuzzy, so a cut moves a border at
  /// most that far (with dot-sized strokes the margin alone marks most of the mesh fuzzy and an
  /// unbounded cut shrank a label to its stroke). 0: no bound (the margin alone).
  double reach = 0.05;
  /// Part cues in the cut's costs (off at 0): the cost across mesh edge e is also multiplied by
  /// the minima rule's factor of strength `minima` (minima_rule.h: cheap cuts at negative minima
  /// of k_min, weak ones too) and the shape diameter's factor of strength `shape_diameter`
  /// (shape_diameter.h: cheap cuts across fast changes of the local diameter). Inside the bounded
  /// band they only move a border to a nearby cue; the propagation's weights are not touched.
  double minima = 0.0;
  double shape_diameter = 0.0;
  /// Faces near a stroke keep its label: a face labeled L as propagated that lies within
  /// stroke_guard × sqrt(the mesh's area) of a scribbled vertex of label L (along face centroids,
  /// through faces labeled L) is sure L, so the cut cannot move a border back toward a stroke
  /// nearer than that. Needs the strokes (refine_face_labels' `strokes`); 0: off.
  double stroke_guard = 0.0;
  /// A pair of labels of which one was drawn with more than one stroke keeps its propagated
  /// border (the cut leaves that pair's band as it is): a second stroke of a label is a
  /// correction, and the cut, which the user does not see, should not move the border the
  /// correction made. Strokes are the connected groups of a label's constrained vertices (two
  /// vertices at most two mesh edges apart are in one group). Needs the strokes; false: off.
  /// Measured (session 8): the robot user (error robot, extra strokes to reach 0.95) dev 0.95 →
  /// 0.74, sweep 2.20 → 2.11; the one-stroke PSB scores do not change. Off: the demo camel's
  /// strokes (several per label) then skip the cut entirely (README, "Strokes a user needs").
  bool keep_corrected_pairs = false;
  /// Corrections keep the borders they made. Which strokes are corrections is given to
  /// refine_face_labels (`corrections`, per constrained vertex): by default the leave-one-out flags
  /// of correction_strokes.h (a stroke of L, L drawn more than once, sharing a region of L with
  /// another stroke of L, whose own vertices the solve without it labels otherwise; the Colorizer,
  /// `colorize` and the server's face labels compute them). Strokes as in keep_corrected_pairs.
  ///  - nearest: each face of L or of a band of L belongs to its nearest stroke of L (along face
  ///    centroids, through such faces); band faces a correction holds keep their propagated label,
  ///    the borders nearer a stroke that is no correction are cut as before;
  ///  - region: every stroke of a (propagated) region of L holding a correction keeps the band
  ///    faces it holds (the whole region's borders);
  ///  - cut: off, the cut as before.
  /// region by default (session 10): the error robot (extra strokes to reach 0.95) dev 0.95 →
  /// 0.74, sweep 2.20 → 2.16, the hint robot's dev 1.66 as before, the PSB one-stroke scores
  /// unchanged (no label drawn twice), the demo camel's cut as with `cut` (179 faces; no stroke of
  /// it is a correction). Session 9's rule (corrections_in_order) could not tell a user who draws
  /// one part in several strokes from one who corrects: the camel's body (4 strokes) counted as
  /// corrected and the cut moved 14 of its faces instead of 179 (README, "Corrections told by
  /// leave-one-out").
  enum class Corrections { cut, nearest, region };
  Corrections keep_corrections = Corrections::region;
  /// How correction_strokes tells a correction (its share and region condition).
  CorrectionOptions correction;
  /// Session 9's rule instead of the `corrections` given: a stroke of L drawn after another stroke
  /// of L whose region of L it shares is a correction (order from the constraints' `strokes`, the
  /// drawing order; none known: no correction). Kept for comparison; off.
  bool corrections_in_order = false;
};

/// The minimum s-t cut of a graph with non-negative capacities (Dinic). Nodes 0..n−1; returns
/// #n flags, 1 for the nodes on the source side of a minimum cut.
std::vector<char> minimum_cut(int n, const std::vector<std::array<int, 2>>& arcs, const std::vector<double>& capacity,
                              int source, int sink);

/// Face labels after the cut: per pair of labels (a, b), the fuzzy faces whose two leading labels
/// are a and b are relabeled by a minimum cut between the sure a faces and the sure b faces next
/// to them. Faces of the band touching neither keep `face_labels`. #F in, #F out.
/// `cut_factors`: #E factors multiplied into the cut costs (the part cues above, computed by the
/// caller, who holds the curvature: Colorizer::cut_factors); empty: none. `strokes`: the
/// constraints `lp` was solved for (their labels are lp's), for RefinementOptions::stroke_guard,
/// keep_corrected_pairs and keep_corrections; null: none of them. `corrections`: per constrained
/// vertex of `strokes`, 1 where its stroke is a correction (correction_strokes.h), for
/// keep_corrections; empty: no correction.
std::vector<int> refine_face_labels(const Mesh& mesh, const Topology& topo, const LabelProbabilities& lp,
                                    const std::vector<int>& face_labels, const RefinementOptions& options,
                                    const std::vector<double>& cut_factors = {}, const Constraints* strokes = nullptr,
                                    const std::vector<char>& corrections = {});

/// Whether refine_face_labels with these options reads the `corrections` flags (so that a caller
/// can skip computing them).
inline bool needs_corrections(const RefinementOptions& options) {
  return options.enabled && options.keep_corrections != RefinementOptions::Corrections::cut &&
         !options.corrections_in_order;
}

}  // namespace polychrome
