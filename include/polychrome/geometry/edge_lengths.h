// polychrome — edge length statistics (the length scales the paper's sizes refer to).
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

/// #E lengths |p_i − p_j| of topo.edges.
std::vector<double> edge_lengths(const Mesh& mesh, const Topology& topo);

/// Exact median b of the lengths of all edges (mean of the two middle ones for an even
/// count); 0 for a mesh without edges. The paper's and rtsc's "feature size".
double median_edge_length(const Mesh& mesh, const Topology& topo);

/// The shortest edge of positive length (ε = ½ of it in Eq. 6); 0 when no edge has length > 0.
double min_edge_length(const Mesh& mesh, const Topology& topo);

}  // namespace polychrome
