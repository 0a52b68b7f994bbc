#include "polychrome/topology.h"

#include <algorithm>
#include <numeric>

namespace polychrome {

int Topology::find_edge(int a, int b) const {
  if (a < 0 || b < 0 || a + 1 >= static_cast<int>(ring_offset.size())) return -1;
  auto first = ring_vertex.begin() + ring_offset[a], last = ring_vertex.begin() + ring_offset[a + 1];
  auto it = std::lower_bound(first, last, b);
  if (it == last || *it != b) return -1;
  return ring_edge[it - ring_vertex.begin()];
}

Topology build_topology(const Mesh& mesh) {
  Topology topo;
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles();
  // Half-edges keyed by (min, max): sort once, unique gives the edges.
  std::vector<std::pair<uint64_t, int>> he;  // key, triangle*3+corner
  he.reserve(3 * static_cast<size_t>(nt));
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      int a = mesh.triangles[t][(k + 1) % 3], b = mesh.triangles[t][(k + 2) % 3];
      if (a == b) continue;  // degenerate corner: no edge
      if (a > b) std::swap(a, b);
      he.push_back({(static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b), 3 * t + k});
    }
  std::sort(he.begin(), he.end());
  topo.triangle_edges.assign(nt, {-1, -1, -1});
  topo.edge_triangle_offset.push_back(0);
  for (size_t i = 0; i < he.size();) {
    size_t j = i;
    const int e = static_cast<int>(topo.edges.size());
    topo.edges.push_back({static_cast<int>(he[i].first >> 32), static_cast<int>(he[i].first & 0xffffffffu)});
    for (; j < he.size() && he[j].first == he[i].first; ++j) {
      int t = he[j].second / 3, k = he[j].second % 3;
      topo.triangle_edges[t][k] = e;
      if (topo.edge_triangles.empty() || topo.edge_triangles.size() == static_cast<size_t>(topo.edge_triangle_offset.back()) ||
          topo.edge_triangles.back() != t)
        topo.edge_triangles.push_back(t);
    }
    topo.edge_triangle_offset.push_back(static_cast<int>(topo.edge_triangles.size()));
    i = j;
  }
  // One-rings.
  std::vector<int> deg(nv + 1, 0);
  for (auto& e : topo.edges) ++deg[e[0] + 1], ++deg[e[1] + 1];
  topo.ring_offset.assign(nv + 1, 0);
  std::partial_sum(deg.begin(), deg.end(), topo.ring_offset.begin());
  topo.ring_vertex.resize(topo.ring_offset.back());
  topo.ring_edge.resize(topo.ring_offset.back());
  std::vector<int> fill(topo.ring_offset.begin(), topo.ring_offset.end() - 1);
  // Edges are sorted by (a, b), so appending in edge order keeps each ring sorted for the
  // neighbours above v; neighbours below v are appended first because (b, v) < (v, x) for b < v.
  for (int e = 0; e < topo.num_edges(); ++e) {
    int a = topo.edges[e][0], b = topo.edges[e][1];
    topo.ring_vertex[fill[b]] = a, topo.ring_edge[fill[b]++] = e;
  }
  for (int e = 0; e < topo.num_edges(); ++e) {
    int a = topo.edges[e][0], b = topo.edges[e][1];
    topo.ring_vertex[fill[a]] = b, topo.ring_edge[fill[a]++] = e;
  }
  // The two passes above append lower neighbours (in increasing order) then higher ones.
  // Vertex-triangle incidence.
  std::vector<int> vt(nv + 1, 0);
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const Tri& tri = mesh.triangles[t];
      if ((k == 1 && tri[1] == tri[0]) || (k == 2 && (tri[2] == tri[0] || tri[2] == tri[1]))) continue;
      ++vt[tri[k] + 1];
    }
  topo.vertex_triangle_offset.assign(nv + 1, 0);
  std::partial_sum(vt.begin(), vt.end(), topo.vertex_triangle_offset.begin());
  topo.vertex_triangles.resize(topo.vertex_triangle_offset.back());
  std::vector<int> vf(topo.vertex_triangle_offset.begin(), topo.vertex_triangle_offset.end() - 1);
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const Tri& tri = mesh.triangles[t];
      if ((k == 1 && tri[1] == tri[0]) || (k == 2 && (tri[2] == tri[0] || tri[2] == tri[1]))) continue;
      topo.vertex_triangles[vf[tri[k]]++] = t;
    }
  return topo;
}

std::vector<int> connected_components(const Mesh& mesh, const Topology& topo, int* count) {
  (void)mesh;  // the vertex count is topo's
  return connected_components(topo, {}, count);
}

std::vector<int> connected_components(const Topology& topo, const std::vector<double>& edge_weight, int* count) {
  const int nv = topo.ring_offset.empty() ? 0 : static_cast<int>(topo.ring_offset.size()) - 1;
  const bool weighted = !edge_weight.empty();
  std::vector<int> comp(nv, -1), stack;
  int c = 0;
  for (int s = 0; s < nv; ++s) {
    if (comp[s] >= 0) continue;
    comp[s] = c;
    stack.push_back(s);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
        const int w = topo.ring_vertex[i];
        if (comp[w] < 0 && (!weighted || edge_weight[topo.ring_edge[i]] != 0.0)) comp[w] = c, stack.push_back(w);
      }
    }
    ++c;
  }
  if (count) *count = c;
  return comp;
}

}  // namespace polychrome
