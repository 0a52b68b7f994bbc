// polychrome — valleys that stop color only between strokes of different colors (valley_gates.h).
#include "polychrome/propagation/valley_gates.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <queue>
#include <utility>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "../core/union_find.h"

namespace polychrome {

ValleyZones valley_zones(const Mesh& mesh, const Topology& topo, const std::vector<char>& valley_triangles) {
  const char* where = "propagation/valley_gates";
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles(), ne = topo.num_edges();
  if (static_cast<int>(valley_triangles.size()) != nt)
    throw InputError(where, "valley triangles", "expected " + std::to_string(nt) + " flags");
  ValleyZones z;
  z.vertex_area.assign(nv, 0.0);
  double area = 0;
  for (int t = 0; t < nt; ++t) {
    const auto& tri = mesh.triangles[t];
    const double a = 0.5 * (mesh.positions[tri[1]] - mesh.positions[tri[0]])
                               .cross(mesh.positions[tri[2]] - mesh.positions[tri[0]])
                               .norm();
    area += a;
    for (int k = 0; k < 3; ++k) z.vertex_area[tri[k]] += a / 3.0;
  }
  z.scale = std::sqrt(area);
  // Components: valley triangles joined through shared vertices (union-find over vertices).
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<char> on_valley(nv, 0);
  for (int t = 0; t < nt; ++t) {
    if (!valley_triangles[t]) continue;
    const auto& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) on_valley[tri[k]] = 1;
    const int r0 = find_root(parent, tri[0]);
    for (int k = 1; k < 3; ++k) {
      const int r = find_root(parent, tri[k]);
      if (r != r0) parent[r] = r0;
    }
  }
  std::vector<int> comp_of_root(nv, -1);
  z.vertex_component.assign(nv, -1);
  z.vertex_distance.assign(nv, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int v = 0; v < nv; ++v) {
    if (!on_valley[v]) continue;
    const int r = find_root(parent, v);
    if (comp_of_root[r] < 0) comp_of_root[r] = z.num_components++;
    z.vertex_component[v] = comp_of_root[r];
    z.vertex_distance[v] = 0;
    queue.push({0.0, v});
  }
  // Multi-source Dijkstra over the edges: each vertex is owned by its nearest component.
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > z.vertex_distance[v]) continue;
    for (int q = topo.ring_offset[v]; q < topo.ring_offset[v + 1]; ++q) {
      const int u = topo.ring_vertex[q];
      const double nd = d + (mesh.positions[u] - mesh.positions[v]).norm();
      if (nd < z.vertex_distance[u]) {
        z.vertex_distance[u] = nd;
        z.vertex_component[u] = z.vertex_component[v];
        queue.push({nd, u});
      }
    }
  }
  z.edge_component.assign(ne, -1);
  for (int e = 0; e < ne; ++e) {
    const int i = topo.edges[e][0], j = topo.edges[e][1];
    z.edge_component[e] = z.vertex_distance[i] <= z.vertex_distance[j] ? z.vertex_component[i] : z.vertex_component[j];
  }
  return z;
}

std::vector<char> kept_valley_components(const ValleyZones& zones, const std::vector<int>& vertex_labels,
                                         const std::vector<double>& vertex_margin, const ValleyGateOptions& options) {
  const int nc = zones.num_components, nv = static_cast<int>(zones.vertex_component.size());
  if (static_cast<int>(vertex_labels.size()) != nv)
    throw InputError("propagation/valley_gates", "vertex labels", "expected " + std::to_string(nv) + " labels");
  if (!vertex_margin.empty() && static_cast<int>(vertex_margin.size()) != nv)
    throw InputError("propagation/valley_gates", "vertex margins", "expected " + std::to_string(nv) + " margins");
  std::vector<char> contested(nc, 0);
  int K = 0;
  for (int l : vertex_labels) K = std::max(K, l + 1);
  std::vector<double> share(size_t(nc) * std::max(K, 1), 0.0);
  const double radius = options.radius * zones.scale;
  for (int v = 0; v < nv; ++v) {
    const int c = zones.vertex_component[v], l = vertex_labels[v];
    if (c < 0 || l < 0 || zones.vertex_distance[v] > radius) continue;
    share[size_t(c) * K + l] += zones.vertex_area[v];
    if (!vertex_margin.empty() && vertex_margin[v] < options.min_margin) contested[c] = 1;
  }
  std::vector<char> kept(nc, 0);
  for (int c = 0; c < nc; ++c) {
    double total = 0, most = 0;
    for (int k = 0; k < K; ++k) {
      total += share[size_t(c) * K + k];
      most = std::max(most, share[size_t(c) * K + k]);
    }
    kept[c] = contested[c] || (total > 0 && (total - most) >= options.min_foreign * total);
  }
  return kept;
}

std::vector<double> valley_gate_factors(const ValleyZones& zones, const std::vector<char>& kept,
                                        const ValleyGateOptions& options) {
  std::vector<double> f(zones.edge_component.size(), 1.0);
  for (size_t e = 0; e < f.size(); ++e) {
    const int c = zones.edge_component[e];
    if (c >= 0 && !kept[c]) f[e] = options.relaxed;
  }
  return f;
}

}  // namespace polychrome
