// polychrome — fuzzy band, then a minimum cut (see label_refinement.h).
#include "polychrome/propagation/label_refinement.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <utility>
#include <functional>
#include <string>

#include <Eigen/Geometry>

#include "polychrome/error.h"

namespace polychrome {

namespace {
constexpr const char* kWhere = "propagation/label_refinement";
}

std::vector<char> minimum_cut(int n, const std::vector<std::array<int, 2>>& arcs, const std::vector<double>& capacity,
                              int source, int sink) {
  if (arcs.size() != capacity.size()) throw InputError(kWhere, "minimum_cut", "arcs and capacities differ in number");
  // Residual graph: arc 2i is i's forward direction, 2i+1 its reverse (capacity 0).
  std::vector<int> head(2 * arcs.size()), next(2 * arcs.size()), first(n, -1);
  std::vector<double> cap(2 * arcs.size());
  for (size_t i = 0; i < arcs.size(); ++i) {
    const int u = arcs[i][0], v = arcs[i][1];
    if (u < 0 || u >= n || v < 0 || v >= n) throw InputError(kWhere, "minimum_cut", "arc out of range");
    head[2 * i] = v, cap[2 * i] = std::max(0.0, capacity[i]), next[2 * i] = first[u], first[u] = static_cast<int>(2 * i);
    head[2 * i + 1] = u, cap[2 * i + 1] = 0, next[2 * i + 1] = first[v], first[v] = static_cast<int>(2 * i + 1);
  }
  std::vector<int> level(n), it(n), queue(n);
  const double eps = 1e-12;
  auto bfs = [&] {
    std::fill(level.begin(), level.end(), -1);
    int qh = 0, qt = 0;
    queue[qt++] = source;
    level[source] = 0;
    while (qh < qt) {
      const int u = queue[qh++];
      for (int a = first[u]; a >= 0; a = next[a])
        if (cap[a] > eps && level[head[a]] < 0) level[head[a]] = level[u] + 1, queue[qt++] = head[a];
    }
    return level[sink] >= 0;
  };
  // Iterative blocking-flow DFS.
  std::vector<int> path_arc(n);
  while (bfs()) {
    for (int u = 0; u < n; ++u) it[u] = first[u];
    for (;;) {
      int u = source, depth = 0;
      bool found = false;
      while (true) {
        if (u == sink) {
          found = true;
          break;
        }
        int& a = it[u];
        while (a >= 0 && !(cap[a] > eps && level[head[a]] == level[u] + 1)) a = next[a];
        if (a < 0) {  // dead end: retreat
          if (depth == 0) break;
          level[u] = -1;
          --depth;
          u = head[path_arc[depth] ^ 1];
          it[u] = next[it[u]];
          continue;
        }
        path_arc[depth++] = a;
        u = head[a];
      }
      if (!found) break;
      double f = std::numeric_limits<double>::infinity();
      for (int d = 0; d < depth; ++d) f = std::min(f, cap[path_arc[d]]);
      for (int d = 0; d < depth; ++d) cap[path_arc[d]] -= f, cap[path_arc[d] ^ 1] += f;
    }
  }
  // Source side: reachable in the residual graph.
  std::vector<char> side(n, 0);
  int qh = 0, qt = 0;
  queue[qt++] = source;
  side[source] = 1;
  while (qh < qt) {
    const int u = queue[qh++];
    for (int a = first[u]; a >= 0; a = next[a])
      if (cap[a] > eps && !side[head[a]]) side[head[a]] = 1, queue[qt++] = head[a];
  }
  return side;
}

std::vector<int> refine_face_labels(const Mesh& mesh, const Topology& topo, const LabelProbabilities& lp,
                                    const std::vector<int>& face_labels, const RefinementOptions& options) {
  const int nf = mesh.num_faces(), K = lp.num_labels;
  if (static_cast<int>(face_labels.size()) != nf)
    throw InputError(kWhere, "face labels", std::to_string(face_labels.size()) + " for " + std::to_string(nf) + " faces");
  if (lp.colored.size() != size_t(mesh.num_vertices()) || lp.p.size() != lp.colored.size() * size_t(std::max(K, 0)))
    throw InputError(kWhere, "probabilities", "sizes do not match the mesh");
  if (!options.enabled || K < 2) return face_labels;
  // Per face: mean propagated values, its two leading labels and their margin.
  std::vector<int> first_label(nf, -1), second_label(nf, -1);
  std::vector<double> margin(nf, 1.0), area(nf, 0.0);
  std::vector<double> mean(K);
  for (int f = 0; f < nf; ++f) {
    std::fill(mean.begin(), mean.end(), 0.0);
    bool colored = true;
    for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1]; ++q) {
      const int v = mesh.face_vertices[q];
      colored = colored && lp.colored[v];
      for (int k = 0; k < K; ++k) mean[k] += lp.p[size_t(v) * K + k];
    }
    if (!colored || face_labels[f] < 0) continue;
    const int n = mesh.face_size(f);
    int a = -1, b = -1;
    for (int k = 0; k < K; ++k) {
      if (a < 0 || mean[k] > mean[a]) b = a, a = k;
      else if (b < 0 || mean[k] > mean[b]) b = k;
    }
    first_label[f] = a, second_label[f] = b;
    margin[f] = (mean[a] - mean[b]) / n;
  }
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Tri& x = mesh.triangles[t];
    area[mesh.triangle_face[t]] +=
        0.5 * (mesh.positions[x[1]] - mesh.positions[x[0]]).cross(mesh.positions[x[2]] - mesh.positions[x[0]]).norm();
  }
  // Dual edges (face pairs across a manifold mesh edge) with their cut costs.
  const std::vector<double> d = concavity_distances(mesh, topo, options.crease);
  double mean_d = 0;
  for (double x : d) mean_d += x;
  mean_d = d.empty() ? 0 : mean_d / static_cast<double>(d.size());
  struct Dual {
    int f, g;
    double cost;
  };
  std::vector<Dual> dual;
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    if (topo.edge_triangle_offset[e + 1] - topo.edge_triangle_offset[e] != 2) continue;
    const int f = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e]]];
    const int g = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e] + 1]];
    if (f == g) continue;
    const double len = (mesh.positions[topo.edges[e][0]] - mesh.positions[topo.edges[e][1]]).norm();
    const double crease = mean_d > 0 ? std::exp(-options.crease.strength * d[e] / mean_d) : 1.0;
    dual.push_back({f, g, len * crease});
  }
  // The data term in the cut's units: a face of mean area at margin 1 weighs as much as cutting
  // `data` mean edges.
  double total_area = 0, total_len = 0;
  for (double x : area) total_area += x;
  for (const Dual& x : dual) total_len += x.cost;
  const double unit = total_area > 0 && !dual.empty() ? (total_len / dual.size()) / (total_area / nf) : 0.0;
  std::vector<char> fuzzy(nf, 0);
  for (int f = 0; f < nf; ++f) fuzzy[f] = first_label[f] >= 0 && margin[f] < options.band;
  if (options.reach > 0) {  // bound the band: faces within reach of the propagated border
    std::vector<Vec3> centroid(nf, Vec3::Zero());
    for (int f = 0; f < nf; ++f) {
      for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1]; ++q) centroid[f] += mesh.positions[mesh.face_vertices[q]];
      centroid[f] /= std::max(1, mesh.face_size(f));
    }
    std::vector<std::vector<int>> adj(nf);
    for (const Dual& x : dual) adj[x.f].push_back(x.g), adj[x.g].push_back(x.f);
    std::vector<double> dist(nf, std::numeric_limits<double>::infinity());
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (const Dual& x : dual)
      if (face_labels[x.f] != face_labels[x.g]) {
        const double h = 0.5 * (centroid[x.f] - centroid[x.g]).norm();
        for (int f : {x.f, x.g})
          if (h < dist[f]) dist[f] = h, queue.push({h, f});
      }
    const double reach = options.reach * std::sqrt(total_area);
    while (!queue.empty()) {
      const auto [d0, f] = queue.top();
      queue.pop();
      if (d0 > dist[f] || d0 > reach) continue;
      for (int g : adj[f]) {
        const double nd = d0 + (centroid[f] - centroid[g]).norm();
        if (nd < dist[g]) dist[g] = nd, queue.push({nd, g});
      }
    }
    for (int f = 0; f < nf; ++f)
      if (dist[f] > reach) fuzzy[f] = 0;
  }
  // One cut per label pair.
  std::map<std::pair<int, int>, std::vector<int>> pairs;
  for (int f = 0; f < nf; ++f)
    if (fuzzy[f]) pairs[{std::min(first_label[f], second_label[f]), std::max(first_label[f], second_label[f])}].push_back(f);
  std::vector<int> out = face_labels;
  std::vector<int> node(nf, -1);
  const double big = 1e30;
  for (const auto& [ab, faces] : pairs) {
    const auto [a, b] = ab;
    for (size_t i = 0; i < faces.size(); ++i) node[faces[i]] = static_cast<int>(i);
    const int n = static_cast<int>(faces.size()), source = n, sink = n + 1;
    std::vector<std::array<int, 2>> arcs;
    std::vector<double> cap;
    bool touches_a = false, touches_b = false;
    for (const Dual& x : dual) {
      const int u = node[x.f] >= 0 && first_label[x.f] >= 0 ? node[x.f] : -1;
      const int v = node[x.g] >= 0 && first_label[x.g] >= 0 ? node[x.g] : -1;
      if (u >= 0 && v >= 0) {
        arcs.push_back({u, v}), cap.push_back(x.cost);
        arcs.push_back({v, u}), cap.push_back(x.cost);
      } else if (u >= 0 || v >= 0) {
        const int inside = u >= 0 ? u : v, other = u >= 0 ? x.g : x.f;
        if (fuzzy[other]) continue;  // another pair's band: no terminal
        if (face_labels[other] == a) arcs.push_back({source, inside}), cap.push_back(big), touches_a = true;
        else if (face_labels[other] == b) arcs.push_back({inside, sink}), cap.push_back(big), touches_b = true;
      }
    }
    if (options.data > 0)
      for (int f : faces) {
        const double w = options.data * unit * area[f] * margin[f];
        if (first_label[f] == a) arcs.push_back({source, node[f]}), cap.push_back(w);
        else arcs.push_back({node[f], sink}), cap.push_back(w);
      }
    if (touches_a && touches_b) {
      const std::vector<char> side = minimum_cut(n + 2, arcs, cap, source, sink);
      // Only faces connected to a terminal change: the source side becomes a, the rest b; parts
      // of the band that touch no sure face keep their labels.
      std::vector<std::vector<int>> adj(n + 2);
      for (const auto& arc : arcs) adj[arc[0]].push_back(arc[1]), adj[arc[1]].push_back(arc[0]);
      std::vector<char> reached(n + 2, 0);
      std::vector<int> queue = {source, sink};
      reached[source] = reached[sink] = 1;
      for (size_t q = 0; q < queue.size(); ++q)
        for (int w : adj[queue[q]])
          if (!reached[w]) reached[w] = 1, queue.push_back(w);
      for (int i = 0; i < n; ++i)
        if (reached[i]) out[faces[i]] = side[i] ? a : b;
    }
    for (int f : faces) node[f] = -1;
  }
  return out;
}

}  // namespace polychrome
