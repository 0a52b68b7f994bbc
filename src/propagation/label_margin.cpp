// polychrome — label margins and uncertain regions (see label_margin.h).
#include "polychrome/propagation/label_margin.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>
#include <string>

#include "polychrome/error.h"
#include "polychrome/geometry/point_areas.h"

namespace polychrome {

namespace {

constexpr const char* kWhere = "propagation/label_margin";

/// The vertex of a region (comp[v] == id) farthest, along its edges, from the region's border
/// (its vertices with a neighbour outside it; the mesh's own boundary does not count): the middle
/// of a band, where a stroke settles the most. Without a border (the whole component is
/// uncertain), the vertex nearest the area-weighted centroid.
int deepest_vertex(const Mesh& mesh, const Topology& topo, const std::vector<int>& vertices, const std::vector<int>& comp,
                   int id, const std::vector<double>& area) {
  std::unordered_map<int, double> dist;
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  for (int v : vertices)
    for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i)
      if (comp[topo.ring_vertex[i]] != id) {
        dist[v] = 0;
        heap.push({0.0, v});
        break;
      }
  if (heap.empty()) {
    Vec3 centroid = Vec3::Zero();
    double total = 0;
    for (int v : vertices) centroid += area[v] * mesh.positions[v], total += area[v];
    centroid /= total;
    int best = vertices[0];
    for (int v : vertices)
      if ((mesh.positions[v] - centroid).squaredNorm() < (mesh.positions[best] - centroid).squaredNorm()) best = v;
    return best;
  }
  int best = heap.top().second;
  double best_d = 0;
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v]) continue;
    if (d > best_d) best_d = d, best = v;
    for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
      const int w = topo.ring_vertex[i];
      if (comp[w] != id) continue;
      const double nd = d + (mesh.positions[v] - mesh.positions[w]).norm();
      auto it = dist.find(w);
      if (it == dist.end() || nd < it->second) {
        dist[w] = nd;
        heap.push({nd, w});
      }
    }
  }
  return best;
}

/// The two labels with the largest values at vertex v (the first leads; ties go to the lower id).
std::array<int, 2> leading_labels(const LabelProbabilities& lp, size_t v) {
  const int K = lp.num_labels;
  std::array<int, 2> top{-1, -1};
  double a = -INFINITY, b = -INFINITY;
  for (int k = 0; k < K; ++k) {
    const double x = lp.p[v * K + k];
    if (x > a) b = a, top[1] = top[0], a = x, top[0] = k;
    else if (x > b) b = x, top[1] = k;
  }
  return top;
}

}  // namespace

std::vector<double> label_margins(const LabelProbabilities& lp) {
  const int K = lp.num_labels;
  const size_t nv = lp.colored.size();
  if (K < 0 || lp.p.size() != nv * static_cast<size_t>(K))
    throw InputError(kWhere, "probabilities", std::to_string(lp.p.size()) + " values for " + std::to_string(nv) +
                                                   " vertices and " + std::to_string(K) + " labels");
  std::vector<double> m(nv, std::numeric_limits<double>::quiet_NaN());
  for (size_t v = 0; v < nv; ++v) {
    if (!lp.colored[v] || K == 0) continue;
    if (K == 1) {
      m[v] = 1.0;
      continue;
    }
    double a = -INFINITY, b = -INFINITY;  // the two largest values
    for (int k = 0; k < K; ++k) {
      const double x = lp.p[v * K + k];
      if (x > a) b = a, a = x;
      else if (x > b) b = x;
    }
    m[v] = std::clamp(a - b, 0.0, 1.0);
  }
  return m;
}

LabelMargin label_margin(const Mesh& mesh, const Topology& topo, const LabelProbabilities& lp,
                         const MarginOptions& options) {
  const int nv = mesh.num_vertices();
  if (static_cast<int>(lp.colored.size()) != nv)
    throw InputError(kWhere, "probabilities",
                     std::to_string(lp.colored.size()) + " vertices for a mesh of " + std::to_string(nv));
  if (!(options.threshold >= 0 && options.threshold <= 1)) throw InputError(kWhere, "options.threshold", "must be in [0, 1]");
  LabelMargin out;
  out.margin = label_margins(lp);
  const std::vector<double> area = point_areas(mesh, topo).vertex;
  double colored_area = 0;
  for (int v = 0; v < nv; ++v)
    if (std::isfinite(out.margin[v])) colored_area += area[v];
  // Connected components of uncertain vertices (breadth first over the one-rings), per pair of
  // leading labels unless options.per_label_pair is false.
  std::vector<char> uncertain(nv, 0);
  for (int v = 0; v < nv; ++v) uncertain[v] = std::isfinite(out.margin[v]) && out.margin[v] < options.threshold;
  // Per uncertain vertex, its unordered pair of leading labels (a * K + b, a < b): with
  // per_label_pair, two neighbours join a region only when their pairs are the same.
  const int K = lp.num_labels;
  std::vector<long long> pair(nv, -1);
  for (int v = 0; v < nv; ++v)
    if (uncertain[v]) {
      const std::array<int, 2> top = leading_labels(lp, static_cast<size_t>(v));
      pair[v] = options.per_label_pair ? static_cast<long long>(std::min(top[0], top[1])) * K + std::max(top[0], top[1]) : 0;
    }
  std::vector<int> comp(nv, -1), queue;
  for (int seed = 0; seed < nv; ++seed) {
    if (!uncertain[seed] || comp[seed] >= 0) continue;
    UncertainRegion r;
    queue.assign(1, seed);
    comp[seed] = seed;
    for (size_t q = 0; q < queue.size(); ++q) {
      const int v = queue[q];
      r.vertices.push_back(v);
      for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
        const int w = topo.ring_vertex[i];
        if (uncertain[w] && comp[w] < 0 && pair[w] == pair[seed]) comp[w] = seed, queue.push_back(w);
      }
    }
    for (int v : r.vertices) {
      r.area += area[v];
      r.min_margin = std::min(r.min_margin, out.margin[v]);
    }
    if (r.area < options.min_area_fraction * colored_area || !(r.area > 0)) continue;
    r.center_vertex = deepest_vertex(mesh, topo, r.vertices, comp, seed, area);
    r.center = mesh.positions[r.center_vertex];
    r.labels = leading_labels(lp, static_cast<size_t>(r.center_vertex));
    for (int v : r.vertices) r.radius = std::max(r.radius, (mesh.positions[v] - r.center).norm());
    std::sort(r.vertices.begin(), r.vertices.end());
    out.regions.push_back(std::move(r));
  }
  std::stable_sort(out.regions.begin(), out.regions.end(),
                   [](const UncertainRegion& a, const UncertainRegion& b) { return a.area > b.area; });
  if (static_cast<int>(out.regions.size()) > options.max_regions) out.regions.resize(std::max(0, options.max_regions));
  return out;
}

}  // namespace polychrome
