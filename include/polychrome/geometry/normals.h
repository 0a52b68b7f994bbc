// polychrome — per-vertex normals (Max 1999 weights, as trimesh2 TriMesh_normals.cc).
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

/// Unit vertex normals n_v = unit(Σ_t N_t / (|e_a|² |e_b|²)), N_t = (p1 − p0) × (p2 − p0) the
/// unnormalized face normal and e_a, e_b the two edges of t at v (Max 1999; docs/algorithm.md §1.1).
/// Never NaN: where the Max sum vanishes (isolated vertex, degenerate faces, cancelling
/// sheets) the area-weighted sum Σ N_t is used, and where that vanishes too, (0, 0, 1).
/// #V entries. Throws InputError when topo does not belong to mesh.
std::vector<Vec3> vertex_normals(const Mesh& mesh, const Topology& topo);

}  // namespace polychrome
