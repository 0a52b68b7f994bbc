// polychrome — internal: a fill-reducing order of a surface mesh's vertex graph by geometric nested
// dissection. Each part of the graph is cut by a plane at the median of its vertices along an axis
// (of the three, the one whose cut leaves the smallest separator); the separator is the vertices of
// one side adjacent to the other side (the smaller of the two such sets); the two sides are ordered
// the same way, recursively, then the separator, last. Parts of at most leaf_size vertices are ordered
// by minimum degree (AMD) on their own subgraph. A surface mesh has separators of O(√n) vertices, so
// the fill is close to METIS's at O(n log n) cost with small constants: no coarsening, no
// refinement (README, "Speed, measured": the 6.4M-face row's ordering).
#pragma once

#include <vector>

#include <Eigen/Core>

namespace polychrome::numerics {

struct GeometricDissectionOptions {
  /// Parts of at most this many vertices are not cut further: AMD orders them (1: cut down to single vertices).
  int leaf_size = 64;
  /// Each cut tries the median planes of the three axes and keeps the smallest separator; false:
  /// the longest axis of the part's bounding box only.
  bool best_axis = true;
};

/// The order (position → vertex) of the n = positions.size() vertices of the graph whose
/// neighbours of v are ring_vertex[ring_offset[v] .. ring_offset[v+1]) (symmetric, no self loops:
/// a Topology's one-rings). A permutation of 0..n−1, separators after the parts they separate.
std::vector<int> geometric_nested_dissection(const std::vector<Eigen::Vector3d>& positions,
                                             const std::vector<int>& ring_offset, const std::vector<int>& ring_vertex,
                                             const GeometricDissectionOptions& options = {});

}  // namespace polychrome::numerics
