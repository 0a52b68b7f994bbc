#include "edge_scale.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

namespace polychrome::numerics {

std::vector<double> endpoint_scale(const Topology& topo, const std::vector<double>& w) {
  const int nv = topo.ring_offset.empty() ? 0 : static_cast<int>(topo.ring_offset.size()) - 1;
  // Per vertex over its ring's edges, then per edge (in parallel; a maximum is order-free).
  std::vector<double> vertex_max(nv, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 1 << 13), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v)
      for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i)
        vertex_max[v] = std::max(vertex_max[v], std::abs(w[topo.ring_edge[i]]));
  });
  std::vector<double> out(topo.edges.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, out.size(), 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t e = r.begin(); e < r.end(); ++e)
      out[e] = std::max(vertex_max[topo.edges[e][0]], vertex_max[topo.edges[e][1]]);
  });
  return out;
}

double median_magnitude(const std::vector<double>& w) {
  if (w.empty()) return 0.0;
  std::vector<double> a(w.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, w.size(), 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t e = r.begin(); e < r.end(); ++e) a[e] = std::abs(w[e]);
  });
  const size_t mid = a.size() / 2;
  std::nth_element(a.begin(), a.begin() + mid, a.end());
  return a[mid];
}

int drop_negligible(const Topology& topo, std::vector<double>& w, double fraction) {
  const std::vector<double> scale = endpoint_scale(topo, w);
  const double median = median_magnitude(w);
  int dropped = 0;
  for (size_t e = 0; e < w.size(); ++e)
    if (w[e] != 0.0 && std::abs(w[e]) < fraction * std::max(scale[e], median)) w[e] = 0.0, ++dropped;
  return dropped;
}

}  // namespace polychrome::numerics
