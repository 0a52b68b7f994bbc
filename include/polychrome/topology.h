// polychrome — edges and one-rings of a triangle mesh (built once, read by every stage).
#pragma once

#include <vector>

#include "polychrome/mesh.h"

namespace polychrome {

/// Undirected edges and adjacency of Mesh::triangles. Works on non-manifold input:
/// an edge may have any number of incident triangles.
struct Topology {
  std::vector<std::array<int, 2>> edges;  ///< #E unique edges (i < j), sorted lexicographically
  std::vector<std::array<int, 3>> triangle_edges;  ///< #T: edge id opposite corner k (edge (t[k+1], t[k+2]))
  // Vertex one-rings in CSR form: the neighbours of v are ring_vertex[ring_offset[v] .. ring_offset[v+1])
  // and ring_edge[...] the corresponding edge ids; neighbours sorted by vertex id.
  std::vector<int> ring_offset;  ///< #V+1
  std::vector<int> ring_vertex;
  std::vector<int> ring_edge;
  // Triangles around each vertex (CSR).
  std::vector<int> vertex_triangle_offset;  ///< #V+1
  std::vector<int> vertex_triangles;
  // Triangles on each edge (CSR); > 2 on non-manifold edges, 1 on boundary edges.
  std::vector<int> edge_triangle_offset;  ///< #E+1
  std::vector<int> edge_triangles;

  int num_edges() const { return static_cast<int>(edges.size()); }
  int degree(int v) const { return ring_offset[v + 1] - ring_offset[v]; }
  /// Edge id of (a, b), or -1 when there is none.
  int find_edge(int a, int b) const;
};

Topology build_topology(const Mesh& mesh);

/// Connected components over the edges (isolated vertices are their own component).
/// Returns #V component ids 0..count-1 and sets *count.
std::vector<int> connected_components(const Mesh& mesh, const Topology& topo, int* count);

/// Connected components over the edges whose weight is not 0 (edge_weight: #E, aligned with
/// topo.edges; empty: every edge), for #V = topo.ring_offset.size() − 1 vertices. The one place
/// components are computed: the propagation system and the feature-line field exclude or fix
/// the components of their weighted graphs that hold no constraint.
std::vector<int> connected_components(const Topology& topo, const std::vector<double>& edge_weight, int* count);

}  // namespace polychrome
