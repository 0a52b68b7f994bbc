// polychrome — private: input checks shared by the geometry and field stages.
#pragma once

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome::detail {

/// Throws InputError unless topo was built from mesh (sizes agree), every triangle index is
/// in range and every position is finite.
inline void check_mesh_topology(const Mesh& mesh, const Topology& topo, const char* where) {
  const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  if (topo.ring_offset.size() != nv + 1 || topo.vertex_triangle_offset.size() != nv + 1 ||
      topo.triangle_edges.size() != nt || topo.edge_triangle_offset.size() != topo.edges.size() + 1)
    throw InputError(where, "topology", "does not match the mesh (" + std::to_string(nv) + " vertices, " +
                                            std::to_string(nt) + " triangles)");
  for (size_t t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k)
      if (mesh.triangles[t][k] < 0 || static_cast<size_t>(mesh.triangles[t][k]) >= nv)
        throw InputError(where, "triangle " + std::to_string(t),
                         "vertex index " + std::to_string(mesh.triangles[t][k]) + " out of range");
  for (size_t v = 0; v < nv; ++v)
    if (!mesh.positions[v].allFinite())
      throw InputError(where, "vertex " + std::to_string(v), "non-finite position");
}

/// The corner of triangle tri at vertex v (the first one on degenerate triangles).
inline int corner_of(const Tri& tri, int v) { return tri[0] == v ? 0 : (tri[1] == v ? 1 : 2); }

}  // namespace polychrome::detail
