// polychrome — valleys that stop color only between strokes of different colors (issue 15).
//
// Eq. 8 penalizes every edge across a valley, also where the valley lies inside one stroke's
// region (the cow's shoulder fold): there it stops the stroke's own color and lets a
// neighbour's reach past it. Here each connected component of valley faces owns the edges
// nearest to it (a multi-source Dijkstra from its vertices); a first solve without penalties
// (the basic weights) gives every vertex a leading label; a component whose zone — the
// vertices it owns within `radius` of it — holds no second label (less than `min_foreign` of
// the zone's area leads with another label) lies inside one region, and its edges' penalties
// are multiplied by `relaxed`. Components the first solve's borders pass near keep Eq. 8.
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct ValleyGateOptions {
  bool enabled = false;
  /// A component's zone: the vertices it owns within this geodesic distance of it, as a fraction
  /// of sqrt(the mesh's area).
  double radius = 0.1;
  /// A component is kept when at least this share of its zone's area leads with a label other
  /// than the zone's majority in the first solve.
  double min_foreign = 0.02;
  /// ... or when the first solve's margin (its two leading labels' difference) falls below
  /// this anywhere in the zone: two labels compete there, even if one leads everywhere.
  double min_margin = 0.3;
  /// A relaxed component's penalties are multiplied by this (0: the valley is dropped).
  double relaxed = 0.0;
};

/// Which valley component owns each edge, from the valley faces alone (computed once per valley set).
struct ValleyZones {
  int num_components = 0;
  std::vector<int> edge_component;    ///< #E: the component nearest to the edge (−1: none reachable)
  std::vector<int> vertex_component;  ///< #V: the nearest component (−1: none reachable)
  std::vector<double> vertex_distance;  ///< #V: the geodesic (Dijkstra) distance to it
  std::vector<double> vertex_area;    ///< #V: a third of the incident faces' area
  double scale = 0;                   ///< sqrt(the mesh's area)
};

/// Components of valley triangles (joined through shared vertices) and the zones they own.
ValleyZones valley_zones(const Mesh& mesh, const Topology& topo, const std::vector<char>& valley_triangles);

/// #components flags, 1 = keep the component's penalties: its zone holds more than one label of
/// `vertex_labels` (#V, −1 = unlabeled, ignored), or a vertex whose `vertex_margin` (#V; empty:
/// no margin test) is below options.min_margin.
std::vector<char> kept_valley_components(const ValleyZones& zones, const std::vector<int>& vertex_labels,
                                         const std::vector<double>& vertex_margin, const ValleyGateOptions& options);

/// #E factors for the penalties: 1 on edges of kept components (and edges owned by none),
/// options.relaxed on the others.
std::vector<double> valley_gate_factors(const ValleyZones& zones, const std::vector<char>& kept,
                                        const ValleyGateOptions& options);

}  // namespace polychrome
