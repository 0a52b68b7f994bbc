#include "polychrome/field/penalties.h"

#include <cmath>

#include <tbb/parallel_for.h>

#include "../geometry/checks.h"
#include "polychrome/error.h"

namespace polychrome {

std::vector<double> edge_penalties(const Mesh& mesh, const Topology& topo, const std::vector<Vec3>& field,
                                   double epsilon) {
  const char* where = "field/penalties";
  detail::check_mesh_topology(mesh, topo, where);
  if (field.size() != mesh.positions.size())
    throw InputError(where, "field", "expected " + std::to_string(mesh.positions.size()) + " vectors, found " +
                                         std::to_string(field.size()));
  if (!(epsilon > 0) || !std::isfinite(epsilon)) throw InputError(where, "epsilon", "must be positive and finite");
  for (size_t v = 0; v < field.size(); ++v) {
    const double n = field[v].norm();
    if (!std::isfinite(n) || (n != 0.0 && std::fabs(n - 1.0) > 1e-6))
      throw InputError(where, "field vector " + std::to_string(v), "is neither unit nor zero");
  }
  const int ne = topo.num_edges();
  std::vector<double> p(ne, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, ne, 8192), [&](const tbb::blocked_range<int>& r) {
    for (int e = r.begin(); e < r.end(); ++e) {
      const int i = topo.edges[e][0], j = topo.edges[e][1];
      const Vec3 &fi = field[i], &fj = field[j];
      if (fi.squaredNorm() == 0.0 || fj.squaredNorm() == 0.0) continue;
      if ((fi - fj).squaredNorm() <= 1e-24) continue;  // equal up to rounding: θ = 0
      const Vec3 d = mesh.positions[i] - mesh.positions[j], delta = fi - fj;
      // δ > 0 ⇔ |d + εΔ|² > |d|² ⇔ 2 d·Δ + ε|Δ|² > 0 (Eq. 6).
      if (2.0 * d.dot(delta) + epsilon * delta.squaredNorm() > 0.0) p[e] = std::min(1.0, 0.5 * delta.norm());
    }
  });
  return p;
}

}  // namespace polychrome
