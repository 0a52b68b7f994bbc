// polychrome — the cotangent Laplacian of Eq. (5).
#pragma once

#include <vector>

#include <Eigen/SparseCore>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct CotanOptions {
  bool clamp_negative = false;  ///< w_ij ← max(w_ij, 0) (restores the maximum principle; docs/algorithm.md §6)
  double max_abs_cot = 1e5;     ///< |cot| clamp for near-degenerate angles
};

/// #E weights w_ij = cot α_ij + cot β_ij of topo.edges: the cotangents of the angles opposite
/// the edge in its triangles (one on a boundary edge, all of them on a non-manifold edge),
/// cot = (a·b)/|a×b|. Triangles with zero area are skipped.
std::vector<double> cotan_weights(const Mesh& mesh, const Topology& topo, const CotanOptions& options = {});

/// #V × #V symmetric L with Δf(v_i) = (L f)_i = Σ_j w_ij (f_i − f_j) (Eq. 5):
/// L_ii = Σ_j w_ij, L_ij = −w_ij. Column-major, every row holds its diagonal (possibly 0).
Eigen::SparseMatrix<double> cotan_laplacian(const Mesh& mesh, const Topology& topo, const CotanOptions& options = {});

/// The same matrix from weights already computed by cotan_weights().
Eigen::SparseMatrix<double> laplacian_from_weights(const Topology& topo, const std::vector<double>& edge_weights);

}  // namespace polychrome
