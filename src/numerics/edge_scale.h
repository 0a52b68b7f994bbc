// polychrome — internal: the local scale of an edge weight, for the floors and negligibility
// thresholds that keep weighted graph Laplacians positive definite in floating point.
#pragma once

#include <vector>

#include "polychrome/topology.h"

namespace polychrome::numerics {

/// Per edge (#E, aligned with topo.edges): the largest |w| among the edges at either endpoint,
/// the edge itself included. A weight far below it vanishes in that endpoint's row sum: an edge
/// of weight t · scale (t ≪ 1) only survives rounding while t stays well above the machine
/// epsilon, whatever the weights elsewhere on the mesh.
std::vector<double> endpoint_scale(const Topology& topo, const std::vector<double>& w);

/// The median of |w| (0 for none).
double median_magnitude(const std::vector<double>& w);

/// w_e ← 0 where |w_e| < fraction × max(endpoint_scale_e, the median |w|): edges that a row sum
/// cannot see. Returns how many were set to 0.
int drop_negligible(const Topology& topo, std::vector<double>& w, double fraction);

}  // namespace polychrome::numerics
