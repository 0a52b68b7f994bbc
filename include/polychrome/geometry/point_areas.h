// polychrome — Voronoi corner and vertex areas (Meyer et al. 2003, as trimesh2 TriMesh_pointareas.cc).
#pragma once

#include <array>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct PointAreas {
  std::vector<double> vertex;                 ///< #V A_v = Σ of its corner areas
  std::vector<std::array<double, 3>> corner;  ///< #T A_j for corner j of each triangle; Σ_j A_j = triangle area
};

/// docs/algorithm.md §1.2. With l_k the edge opposite corner k, c_k = l_k²(l_{k+1}² + l_{k+2}² − l_k²):
///   non-obtuse triangle: A_j = ½·area·(c_{j+1} + c_{j+2}) / (c_0 + c_1 + c_2) (Voronoi area);
///   obtuse at k: each other corner j gets ⅛·l_jk²·tan(angle_j) (its part closer to it than to k),
///   corner k the remainder.
/// Degenerate triangles (zero area or zero-length edges) get 0 at all three corners.
PointAreas point_areas(const Mesh& mesh, const Topology& topo);

}  // namespace polychrome
