// polychrome — a concavity-aware dihedral factor for the propagation weights (Lai et al. 2008,
// "Fast mesh segmentation using random walks"): part borders run along concave creases, so an
// edge whose two triangles fold inward conducts less color than a convex one of the same angle.
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct ConcavityOptions {
  /// factor = exp(−strength · d / mean d); 0 turns the term off (every factor 1).
  double strength = 0.0;
  double concave_eta = 1.0;  ///< d = η (1 − cos θ) with θ the angle between the face normals:
  double convex_eta = 0.2;   ///< Lai et al.'s η, 1 on concave and 0.2 on convex edges
};

/// Per edge, d_e = η (1 − n₁·n₂) of its two triangles (0 on boundary and non-manifold edges and
/// next to degenerate triangles). An edge is concave when the far vertex of one triangle lies
/// above the other triangle's plane.
std::vector<double> concavity_distances(const Mesh& mesh, const Topology& topo, const ConcavityOptions& options = {});

/// #E factors in (0, 1]: exp(−strength · d_e / mean d) (all 1 when strength is 0 or every d is 0).
std::vector<double> concavity_factors(const Mesh& mesh, const Topology& topo, const ConcavityOptions& options);

}  // namespace polychrome
