// polychrome — concavity-aware dihedral factors (see concavity_weights.h).
#include "polychrome/propagation/concavity_weights.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "polychrome/error.h"

namespace polychrome {

std::vector<double> concavity_distances(const Mesh& mesh, const Topology& topo, const ConcavityOptions& options) {
  if (!(options.concave_eta >= 0 && options.convex_eta >= 0 && std::isfinite(options.concave_eta) &&
        std::isfinite(options.convex_eta)))
    throw InputError("propagation/concavity_weights", "options.eta", "must be >= 0 and finite");
  const size_t ne = topo.edges.size();
  std::vector<double> d(ne, 0.0);
  auto normal = [&](int t) {
    const Tri& x = mesh.triangles[t];
    return Vec3((mesh.positions[x[1]] - mesh.positions[x[0]]).cross(mesh.positions[x[2]] - mesh.positions[x[0]]));
  };
  auto far_vertex = [&](int t, int a, int b) {
    for (int v : mesh.triangles[t])
      if (v != a && v != b) return v;
    return -1;
  };
  for (size_t e = 0; e < ne; ++e) {
    if (topo.edge_triangle_offset[e + 1] - topo.edge_triangle_offset[e] != 2) continue;
    const int t1 = topo.edge_triangles[topo.edge_triangle_offset[e]], t2 = topo.edge_triangles[topo.edge_triangle_offset[e] + 1];
    Vec3 n1 = normal(t1), n2 = normal(t2);
    const double l1 = n1.norm(), l2 = n2.norm();
    if (!(l1 > 0) || !(l2 > 0)) continue;
    n1 /= l1, n2 /= l2;
    const int a = topo.edges[e][0], b = topo.edges[e][1];
    const int f2 = far_vertex(t2, a, b);
    if (f2 < 0) continue;
    const bool concave = (mesh.positions[f2] - mesh.positions[a]).dot(n1) > 0;
    d[e] = (concave ? options.concave_eta : options.convex_eta) * std::max(0.0, 1.0 - n1.dot(n2));
  }
  return d;
}

std::vector<double> concavity_factors(const Mesh& mesh, const Topology& topo, const ConcavityOptions& options) {
  if (!(options.strength >= 0 && std::isfinite(options.strength)))
    throw InputError("propagation/concavity_weights", "options.strength", "must be >= 0 and finite");
  std::vector<double> f(topo.edges.size(), 1.0);
  if (options.strength == 0) return f;
  const std::vector<double> d = concavity_distances(mesh, topo, options);
  double mean = 0;
  for (double x : d) mean += x;
  if (!d.empty()) mean /= static_cast<double>(d.size());
  if (!(mean > 0)) return f;
  for (size_t e = 0; e < d.size(); ++e) f[e] = std::exp(-options.strength * d[e] / mean);
  return f;
}

}  // namespace polychrome
