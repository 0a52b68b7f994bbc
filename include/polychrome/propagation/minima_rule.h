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
  /// factor = exp(−strength · (m_a + m_b) / (2 mean m)) over an edge (a, b); 0 turns the term off.
  double strength = 1.0;
};

/// Per vertex, m_v = −k_min(v) where k_min = min(k1, k2) < 0 is no larger than k_min at the
/// one-ring neighbours nearest to either side along its principal direction (a negative minimum
/// across the line it lies on), else 0.
std::vector<double> negative_minima(const Mesh& mesh, const Topology& topo, const Curvature& curvature);

/// #E factors in (0, 1]: exp(−strength · (m_a + m_b) / (2 · mean of m over the minima)); all 1
/// when strength is 0 or no vertex is a negative minimum.
std::vector<double> minima_factors(const Mesh& mesh, const Topology& topo, const Curvature& curvature,
                                   const MinimaOptions& options);

}  // namespace polychrome
