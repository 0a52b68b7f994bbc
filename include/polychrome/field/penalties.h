// polychrome — similarity penalties from the feature line field (Sec. 4.3, Eqs. 6-7).
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

/// #E penalties P_ij of topo.edges. With the vertices moved by ε along their field vectors,
///   δ_ij = |(v_i + εF_i) − (v_j + εF_j)| − |v_i − v_j|                     (Eq. 6)
///   P_ij = sin(θ_ij / 2) = |F_i − F_j| / 2 if δ_ij > 0, else 0              (Eq. 7)
/// (θ_ij the angle between the unit vectors F_i, F_j). P = 0 where either F is 0 (undefined).
/// δ's sign is computed without cancellation: sign(2ε d·Δ + ε²|Δ|²), d = v_i − v_j, Δ = F_i − F_j.
/// The caller applies Eq. 8, ŝ_ij = s_ij (1 − P_ij). epsilon: half the shortest edge (paper);
/// must be > 0. field: #V vectors, unit or 0. Throws InputError otherwise.
std::vector<double> edge_penalties(const Mesh& mesh, const Topology& topo, const std::vector<Vec3>& field,
                                   double epsilon);

}  // namespace polychrome
