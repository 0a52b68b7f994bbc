#include "polychrome/geometry/cotan_laplacian.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

#include "checks.h"

namespace polychrome {

std::vector<double> cotan_weights(const Mesh& mesh, const Topology& topo, const CotanOptions& options) {
  detail::check_mesh_topology(mesh, topo, "geometry/cotan_laplacian");
  if (!(options.max_abs_cot > 0))
    throw InputError("geometry/cotan_laplacian", "max_abs_cot", "must be positive");
  const int ne = topo.num_edges();
  std::vector<double> w(ne, 0.0);
  // Per edge: gather the cotangents of the corners opposite it (race-free).
  tbb::parallel_for(tbb::blocked_range<int>(0, ne, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int e = r.begin(); e < r.end(); ++e) {
      double sum = 0;
      for (int i = topo.edge_triangle_offset[e]; i < topo.edge_triangle_offset[e + 1]; ++i) {
        const int t = topo.edge_triangles[i];
        const Tri& tri = mesh.triangles[t];
        for (int k = 0; k < 3; ++k) {
          if (topo.triangle_edges[t][k] != e) continue;
          const Vec3& p = mesh.positions[tri[k]];
          const Vec3 a = mesh.positions[tri[(k + 1) % 3]] - p, b = mesh.positions[tri[(k + 2) % 3]] - p;
          const double cross = a.cross(b).norm();
          if (!(cross > 0) || !std::isfinite(cross)) continue;  // zero-area triangle: skipped
          const double cot = std::clamp(a.dot(b) / cross, -options.max_abs_cot, options.max_abs_cot);
          sum += cot;
        }
      }
      w[e] = options.clamp_negative ? std::max(sum, 0.0) : sum;
    }
  });
  return w;
}

Eigen::SparseMatrix<double> laplacian_from_weights(const Topology& topo, const std::vector<double>& edge_weights) {
  if (edge_weights.size() != topo.edges.size())
    throw InputError("geometry/cotan_laplacian", "edge_weights",
                     "expected " + std::to_string(topo.edges.size()) + ", found " + std::to_string(edge_weights.size()));
  const int nv = static_cast<int>(topo.ring_offset.size()) - 1;
  // Direct CSC fill: column v holds its sorted one-ring plus the diagonal (symmetric matrix).
  Eigen::SparseMatrix<double> L(nv, nv);
  const int nnz = topo.ring_offset[nv] + nv;
  L.resizeNonZeros(nnz);
  int* outer = L.outerIndexPtr();
  int* inner = L.innerIndexPtr();
  double* val = L.valuePtr();
  for (int v = 0; v <= nv; ++v) outer[v] = topo.ring_offset[v] + v;
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      int pos = outer[v], diag = -1;
      double sum = 0;
      for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
        const int u = topo.ring_vertex[i];
        if (diag < 0 && u > v) diag = pos++;
        const double w = edge_weights[topo.ring_edge[i]];
        inner[pos] = u, val[pos] = -w, ++pos;
        sum += w;
      }
      if (diag < 0) diag = pos++;
      inner[diag] = v, val[diag] = sum;
    }
  });
  return L;
}

Eigen::SparseMatrix<double> cotan_laplacian(const Mesh& mesh, const Topology& topo, const CotanOptions& options) {
  return laplacian_from_weights(topo, cotan_weights(mesh, topo, options));
}

}  // namespace polychrome
