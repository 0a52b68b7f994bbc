// polychrome — what a face labeling's borders cost in the border cut's metric ("fuzzy, then cut",
// label_refinement.h): the sum over the mesh edges between faces of different labels of
// |e| · exp(−s · d_e / mean d), d the concavity distance of concavity_weights.h (short borders
// along concave creases are cheap), divided by sqrt(the mesh's area). Label-free: it reads the
// mesh and the labels only. Colorizer::solve uses it to choose among readings of the same
// propagated values (BorderChoiceOptions).
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/propagation/concavity_weights.h"
#include "polychrome/topology.h"

namespace polychrome {

struct BorderChoiceOptions {
  /// Distance compensation strengths (distance_compensation.h) tried besides the configured one
  /// (ColorizerOptions::distance_compensation, 0 by default): each reading's face labels (after
  /// the bottleneck flood and the cut, when on) are scored by border_crease_cost, and the
  /// cheapest reading is kept (its probabilities, colors and labels; ties: the configured one).
  /// Empty: off (the default). Each entry ≥ 0 and finite. Measured (PSB, one stroke per
  /// segment): {1}: dev 0.9470 → 0.9481, sweep 0.9231 → 0.9242; {1, 2}: 0.9488 / 0.9244; but
  /// {1.5}: 0.9464 / 0.9230, {0.5}: 0.9480 / 0.9231 (README, "Choosing among variants per mesh").
  std::vector<double> compensation;
  /// The crease metric (the cut's: concave η 1, convex 0.2, strength 3).
  ConcavityOptions crease = [] {
    ConcavityOptions c;
    c.strength = 3.0;
    return c;
  }();
};

/// The metric per mesh edge: |e| · exp(−crease.strength · d_e / mean d) for an edge between two
/// triangles of different faces, 0 for any other (boundary, non-manifold, inside one polygon). The
/// border cut (label_refinement.cpp) cuts across edges at these costs; border_crease_cost sums them.
std::vector<double> crease_cut_costs(const Mesh& mesh, const Topology& topo, const ConcavityOptions& crease);

/// The cost above for `face_labels` (#F, one per mesh face; faces of mesh.triangle_face). Edges
/// with other than two triangles, or between two triangles of one face, count nothing. 0 for a
/// mesh without area. Throws InputError when the labels are not one per face.
double border_crease_cost(const Mesh& mesh, const Topology& topo, const std::vector<int>& face_labels,
                          const ConcavityOptions& crease);

}  // namespace polychrome
