// polychrome — principal curvatures, directions and their derivatives
// (Rusinkiewicz 2004, "Estimating curvatures and their derivatives on triangle meshes",
// as trimesh2 TriMesh_curvature.cc; docs/algorithm.md §1).
#pragma once

#include <array>
#include <vector>

#include "polychrome/geometry/point_areas.h"
#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct CurvatureOptions {
  bool derivatives = true;  ///< also compute dcurv (the valley test of Sec. 4.2 needs it)
  /// The mesh's point_areas(), when the caller already has them (null: computed here). A caller
  /// that fits several times on one mesh (the valleys' refit) computes them once.
  const PointAreas* areas = nullptr;
};

/// Per-vertex curvature in the trimesh2 convention (#V entries each).
struct Curvature {
  std::vector<double> k1, k2;  ///< principal curvatures, |k1| >= |k2|, signed: convex (sphere, outward normals) > 0
  std::vector<Vec3> d1, d2;    ///< unit principal directions, d2 = n × d1
  /// (a, b, c, d) = (∂k1/∂d1, ∂k1/∂d2, ∂k2/∂d1, ∂k2/∂d2), the fully symmetric derivative
  /// tensor C111, C112, C122, C222 in the (d1, d2) frame; flipping d1 negates all four.
  /// Empty when !options.derivatives.
  std::vector<std::array<double, 4>> dcurv;
};

/// Per triangle: least-squares second fundamental form II from the variation of the vertex
/// normals along the three edges (II·(u_j, v_j) ≈ (Δn_j·t, Δn_j·b)); moved to each corner's
/// vertex frame and averaged with weights A_j / A_v (Voronoi corner areas); diagonalized.
/// Derivatives: per triangle least-squares fit of ΔII along the edges, third-order change of
/// basis to the vertices, same weights. Triangles with zero area or a singular fit are
/// skipped; vertices without any usable triangle keep k1 = k2 = 0 and dcurv = 0. Never NaN.
/// normals: #V unit vertex normals (vertex_normals()). Throws InputError on size mismatch.
Curvature principal_curvatures(const Mesh& mesh, const Topology& topo, const std::vector<Vec3>& normals,
                               const CurvatureOptions& options = {});

/// (Re)computes curvature.dcurv from its k1, k2, d1, d2 (the vertex normal being d1 × d2), e.g.
/// after smooth_curvature(). Same fit and weights as principal_curvatures().
/// areas: the mesh's point_areas() when the caller has them (null: computed here).
void curvature_derivatives(const Mesh& mesh, const Topology& topo, Curvature& curvature,
                           const PointAreas* areas = nullptr);

/// #V mean curvature H = (k1 + k2) / 2 (convex positive: 1/r on a sphere of radius r).
std::vector<double> mean_curvature(const Curvature& curvature);

}  // namespace polychrome
