// polychrome — the automatic choice of the proxy path (proxy_budget.h).
#include "polychrome/multires/proxy_budget.h"

#include <algorithm>

#include "polychrome/memory_budget.h"

namespace polychrome {

int auto_proxy_faces(const Mesh& mesh, size_t available, int labels, const ProxyBudgetOptions& options) {
  const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  const size_t full = estimated_pipeline_bytes(nv, nt, labels);
  if (full <= available) return 0;
  const double fixed = options.bytes_per_triangle * double(nt) + options.band_bytes;
  const double left = double(available) - fixed;
  // estimated_pipeline_bytes is linear in the counts: its cost of one triangle (with half a vertex).
  const double per_triangle = double(estimated_pipeline_bytes(500000, 1000000, labels)) / 1e6;
  const double fit = left > 0 ? left / per_triangle : 0.0;
  return static_cast<int>(std::clamp(fit, 1000.0, double(std::min<size_t>(size_t(options.max_faces), nt))));
}

int interactive_proxy_faces(const Mesh& mesh, size_t available, int labels, const ProxyBudgetOptions& options) {
  const int fit = auto_proxy_faces(mesh, available, labels, options);
  if (fit == 0 && mesh.num_triangles() <= options.interactive_above) return 0;
  return fit == 0 ? options.interactive_faces : std::min(fit, options.interactive_faces);
}

}  // namespace polychrome
