// polychrome — the minima rule (Hoffman & Richards 1984): part boundaries run along negative
// minima of the principal curvature. The valleys (field/valleys.h) are its strong, connected
// form; this term lowers the propagation weight at every negative minimum of the smaller
// principal curvature, weak ones too, without the valley test's threshold and derivatives.
#pragma once

#include <vector>

#include "polychrome/geometry/curvature.h"
#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct MinimaOptions {
  /// factor = exp(−strength · (w_a m_a + w_b m_b) / (2 mean m)) over an edge (a, b); 0 turns the
  /// term off. 2 with across = 1 (the defaults since session 7): PSB dev 0.9455 → 0.9470, sweep
  /// 0.9220 → 0.9231 against strength 1, across 0 (README, "Quality, measured").
  double strength = 2.0;
  /// How much of the factor depends on the edge's direction, in [0, 1]: at a minimum v the edge
  /// counts w_v = (1 − across) + across · cos²(e_t, d_min(v)) of m_v, e_t = the edge projected
  /// onto v's tangent plane, d_min(v) = the principal direction of k_min (across the line of
  /// minima). 0 = every edge at a minimum alike; 1 (default) = an edge along a groove keeps its
  /// weight, one across it is weakened fully (so a stroke inside a groove-shaped region spreads
  /// along it).
  double across = 1.0;
};

/// Per vertex, m_v = −k_min(v) where k_min = min(k1, k2) < 0 is no larger than k_min at the
/// one-ring neighbours nearest to either side along its principal direction (a negative minimum
/// across the line it lies on), else 0.
std::vector<double> negative_minima(const Mesh& mesh, const Topology& topo, const Curvature& curvature);

/// #E factors in (0, 1]: exp(−strength · (w_a m_a + w_b m_b) / (2 · mean of m over the minima)),
/// w as MinimaOptions::across says (1 when across is 0); all 1 when strength is 0 or no vertex
/// is a negative minimum. Throws InputError for a strength < 0 or an across outside [0, 1].
std::vector<double> minima_factors(const Mesh& mesh, const Topology& topo, const Curvature& curvature,
                                   const MinimaOptions& options);

}  // namespace polychrome
