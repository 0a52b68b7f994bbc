// polychrome — the edge similarities of Eq. (2).
#pragma once

#include <vector>

#include "polychrome/descriptors/diffusion_distance.h"
#include "polychrome/topology.h"

namespace polychrome {

/// #E diffusion distances D(h_i, h_j) (Eq. 1) of the endpoints of topo.edges, from their
/// pyramids (diffusion_pyramids(), #V). Throws InputError when an edge refers to a vertex the
/// pyramids do not cover. TBB-parallel.
std::vector<double> edge_diffusion_distances(const Topology& topo, const std::vector<DiffusionPyramid>& pyramids);

/// Eq. (2): s_ij = (MaxD − D_ij) / MaxD, MaxD the largest D over all edges, so s ∈ [0, 1] and
/// the least similar pair of neighbours gets 0. When MaxD = 0 (every descriptor equal, e.g. a
/// plane) every s_ij = 1. Throws InputError on a negative or non-finite distance.
std::vector<double> edge_similarity(const std::vector<double>& distances);

}  // namespace polychrome
