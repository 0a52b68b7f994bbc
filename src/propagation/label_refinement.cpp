// polychrome — fuzzy band, then a minimum cut (see label_refinement.h).
//
// Cost linear in the faces: the band splits, per pair of labels, into connected components that
// share nothing but the terminals, so each is cut on its own (in parallel) by Boykov–Kolmogorov
// (Boost.Graph), whose search trees are reused between augmentations — on these planar, short-
// range graphs its work grows with the band, where Dinic's phases grew with the band's width too.
#include "polychrome/propagation/label_refinement.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/property_map/property_map.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "polychrome/propagation/border_cost.h"

namespace polychrome {

namespace {
constexpr const char* kWhere = "propagation/label_refinement";
constexpr double kSaturated = 1e-12;  // a residual capacity at most this is a saturated arc

/// A flow network in compressed rows: arc a goes from the node whose row holds it to head[a];
/// reverse[a] is its paired arc (a → b and b → a are each other's reverse).
struct Network {
  int n = 0;
  std::vector<int> offset, head, reverse;
  std::vector<double> capacity;
};

/// Source side of a minimum cut of `net`: the nodes reachable from `source` in the residual graph
/// of a maximum flow (the smallest source side, the same for every maximum flow).
std::vector<char> source_side(const Network& net, int source, int sink) {
  using Graph = boost::compressed_sparse_row_graph<boost::directedS>;
  std::vector<std::pair<int, int>> arcs;
  arcs.reserve(net.head.size());
  for (int u = 0; u < net.n; ++u)
    for (int a = net.offset[u]; a < net.offset[u + 1]; ++a) arcs.emplace_back(u, net.head[a]);
  // Sorted by tail already: the graph's edge index of each arc is its position in `arcs`.
  const Graph g(boost::edges_are_sorted, arcs.begin(), arcs.end(), net.n);
  using Edge = boost::graph_traits<Graph>::edge_descriptor;
  std::vector<Edge> edge_of(arcs.size());
  const auto eindex = get(boost::edge_index, g);
  for (auto [e, end] = edges(g); e != end; ++e) edge_of[get(eindex, *e)] = *e;
  std::vector<Edge> reverse(arcs.size()), predecessor(net.n);
  for (size_t a = 0; a < arcs.size(); ++a) reverse[a] = edge_of[net.reverse[a]];
  std::vector<double> residual(arcs.size());
  std::vector<boost::default_color_type> color(net.n);
  std::vector<long> distance(net.n);
  const auto vindex = get(boost::vertex_index, g);
  boost::boykov_kolmogorov_max_flow(
      g, boost::make_iterator_property_map(net.capacity.data(), eindex),
      boost::make_iterator_property_map(residual.data(), eindex), boost::make_iterator_property_map(reverse.data(), eindex),
      boost::make_iterator_property_map(predecessor.data(), vindex), boost::make_iterator_property_map(color.data(), vindex),
      boost::make_iterator_property_map(distance.data(), vindex), vindex, source, sink);
  std::vector<char> side(net.n, 0);
  std::vector<int> queue = {source};
  side[source] = 1;
  for (size_t q = 0; q < queue.size(); ++q)
    for (int a = net.offset[queue[q]]; a < net.offset[queue[q] + 1]; ++a)
      if (residual[a] > kSaturated && !side[net.head[a]]) side[net.head[a]] = 1, queue.push_back(net.head[a]);
  return side;
}

}  // namespace

std::vector<char> minimum_cut(int n, const std::vector<std::array<int, 2>>& arcs, const std::vector<double>& capacity,
                              int source, int sink) {
  if (arcs.size() != capacity.size()) throw InputError(kWhere, "minimum_cut", "arcs and capacities differ in number");
  if (source < 0 || source >= n || sink < 0 || sink >= n || source == sink)
    throw InputError(kWhere, "minimum_cut", "source or sink out of range");
  // Each arc gets a reverse of capacity 0.
  Network net;
  net.n = n;
  net.offset.assign(n + 1, 0);
  for (const auto& arc : arcs) {
    if (arc[0] < 0 || arc[0] >= n || arc[1] < 0 || arc[1] >= n) throw InputError(kWhere, "minimum_cut", "arc out of range");
    ++net.offset[arc[0] + 1], ++net.offset[arc[1] + 1];
  }
  for (int u = 0; u < n; ++u) net.offset[u + 1] += net.offset[u];
  std::vector<int> fill(net.offset.begin(), net.offset.end() - 1);
  net.head.resize(2 * arcs.size()), net.reverse.resize(2 * arcs.size()), net.capacity.resize(2 * arcs.size());
  for (size_t i = 0; i < arcs.size(); ++i) {
    const int u = arcs[i][0], v = arcs[i][1], p = fill[u]++, q = fill[v]++;
    net.head[p] = v, net.capacity[p] = std::max(0.0, capacity[i]), net.reverse[p] = q;
    net.head[q] = u, net.capacity[q] = 0, net.reverse[q] = p;
  }
  return source_side(net, source, sink);
}

std::vector<int> refine_face_labels(const Mesh& mesh, const Topology& topo, const LabelProbabilities& lp,
                                    const std::vector<int>& face_labels, const RefinementOptions& options,
                                    const std::vector<double>& cut_factors, const Constraints* strokes,
                                    const std::vector<char>& corrections) {
  const int nf = mesh.num_faces(), K = lp.num_labels;
  if (static_cast<int>(face_labels.size()) != nf)
    throw InputError(kWhere, "face labels", std::to_string(face_labels.size()) + " for " + std::to_string(nf) + " faces");
  if (lp.colored.size() != size_t(mesh.num_vertices()) || lp.p.size() != lp.colored.size() * size_t(std::max(K, 0)))
    throw InputError(kWhere, "probabilities", "sizes do not match the mesh");
  if (!cut_factors.empty() && cut_factors.size() != topo.edges.size())
    throw InputError(kWhere, "cut factors", std::to_string(cut_factors.size()) + " for " + std::to_string(topo.edges.size()) + " edges");
  if (strokes) {
    if (strokes->vertices.size() != strokes->labels.size())
      throw InputError(kWhere, "strokes", "vertices and labels differ in number");
    for (size_t i = 0; i < strokes->vertices.size(); ++i)
      if (strokes->vertices[i] < 0 || strokes->vertices[i] >= mesh.num_vertices() || strokes->labels[i] < 0 ||
          strokes->labels[i] >= K)
        throw InputError(kWhere, "strokes", "a constrained vertex or its label is out of range");
    if (!strokes->strokes.empty() && strokes->strokes.size() != strokes->vertices.size())
      throw InputError(kWhere, "strokes", "stroke indices and vertices differ in number");
  }
  if (!corrections.empty() && (!strokes || corrections.size() != strokes->vertices.size()))
    throw InputError(kWhere, "corrections", std::to_string(corrections.size()) + " flags for " +
                                                std::to_string(strokes ? strokes->vertices.size() : 0) + " constrained vertices");
  if (!options.enabled || K < 2) return face_labels;
  // Per face: mean propagated values, its two leading labels and their margin.
  std::vector<int> first_label(nf, -1), second_label(nf, -1);
  std::vector<double> margin(nf, 1.0), area(nf, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nf, 16384), [&](const tbb::blocked_range<int>& r) {
    std::vector<double> mean(K);
    for (int f = r.begin(); f < r.end(); ++f) {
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
  });
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Tri& x = mesh.triangles[t];
    area[mesh.triangle_face[t]] +=
        0.5 * (mesh.positions[x[1]] - mesh.positions[x[0]]).cross(mesh.positions[x[2]] - mesh.positions[x[0]]).norm();
  }
  // Dual edges (face pairs across a manifold mesh edge) with their cut costs.
  const std::vector<double> crease = crease_cut_costs(mesh, topo, options.crease);  // border_cost.h
  const size_t ne = topo.edges.size();
  std::vector<int> dual_f(ne, -1), dual_g(ne, -1);
  std::vector<double> dual_cost(ne, 0.0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ne, 16384), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t e = r.begin(); e < r.end(); ++e) {
      if (topo.edge_triangle_offset[e + 1] - topo.edge_triangle_offset[e] != 2) continue;
      const int f = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e]]];
      const int g = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e] + 1]];
      if (f == g) continue;
      dual_f[e] = f, dual_g[e] = g, dual_cost[e] = crease[e] * (cut_factors.empty() ? 1.0 : cut_factors[e]);
    }
  });
  // Per face, its dual edges (in edge order): neighbour and cost.
  std::vector<int> adj_offset(nf + 1, 0);
  size_t num_dual = 0;
  double total_len = 0;
  for (size_t e = 0; e < ne; ++e)
    if (dual_f[e] >= 0) ++adj_offset[dual_f[e] + 1], ++adj_offset[dual_g[e] + 1], ++num_dual, total_len += dual_cost[e];
  for (int f = 0; f < nf; ++f) adj_offset[f + 1] += adj_offset[f];
  std::vector<int> adj_face(adj_offset[nf]);
  std::vector<double> adj_cost(adj_offset[nf]);
  {
    std::vector<int> fill(adj_offset.begin(), adj_offset.end() - 1);
    for (size_t e = 0; e < ne; ++e)
      if (dual_f[e] >= 0) {
        const int f = dual_f[e], g = dual_g[e], p = fill[f]++, q = fill[g]++;
        adj_face[p] = g, adj_cost[p] = dual_cost[e];
        adj_face[q] = f, adj_cost[q] = dual_cost[e];
      }
  }
  // The data term in the cut's units: a face of mean area at margin 1 weighs as much as cutting
  // `data` mean edges.
  double total_area = 0;
  for (double x : area) total_area += x;
  const double unit = total_area > 0 && num_dual > 0 ? (total_len / num_dual) / (total_area / nf) : 0.0;
  std::vector<char> fuzzy(nf, 0);
  for (int f = 0; f < nf; ++f) fuzzy[f] = first_label[f] >= 0 && margin[f] < options.band;
  const bool guard = strokes && options.stroke_guard > 0 && !strokes->vertices.empty();
  std::vector<Vec3> centroid;
  const bool corrected = strokes && options.keep_corrections != RefinementOptions::Corrections::cut && !strokes->vertices.empty();
  if (options.reach > 0 || guard || corrected) {
    centroid.assign(nf, Vec3::Zero());
    tbb::parallel_for(tbb::blocked_range<int>(0, nf, 16384), [&](const tbb::blocked_range<int>& r) {
      for (int f = r.begin(); f < r.end(); ++f) {
        for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1]; ++q) centroid[f] += mesh.positions[mesh.face_vertices[q]];
        centroid[f] /= std::max(1, mesh.face_size(f));
      }
    });
  }
  // Dijkstra over face centroids from the faces `dist` seeds (also pushed on `queue`), up to
  // `bound`: faces beyond it keep their distance (infinity) and are not expanded; within_label
  // spreads only between faces of the same label.
  using Item = std::pair<double, int>;
  using Queue = std::priority_queue<Item, std::vector<Item>, std::greater<Item>>;
  auto spread = [&](std::vector<double>& dist, Queue& queue, double bound, bool within_label) {
    while (!queue.empty()) {
      const auto [d0, f] = queue.top();
      queue.pop();
      if (d0 > dist[f] || d0 > bound) continue;
      for (int i = adj_offset[f]; i < adj_offset[f + 1]; ++i) {
        const int g = adj_face[i];
        if (within_label && face_labels[g] != face_labels[f]) continue;
        const double nd = d0 + (centroid[f] - centroid[g]).norm();
        if (nd < dist[g] && nd <= bound) dist[g] = nd, queue.push({nd, g});
      }
    }
  };
  if (options.reach > 0) {  // bound the band: faces within reach of the propagated border
    std::vector<double> dist(nf, std::numeric_limits<double>::infinity());
    Queue queue;
    for (size_t e = 0; e < ne; ++e)
      if (dual_f[e] >= 0 && face_labels[dual_f[e]] != face_labels[dual_g[e]]) {
        const double h = 0.5 * (centroid[dual_f[e]] - centroid[dual_g[e]]).norm();
        for (int f : {dual_f[e], dual_g[e]})
          if (h < dist[f]) dist[f] = h, queue.push({h, f});
      }
    const double reach = options.reach * std::sqrt(total_area);
    spread(dist, queue, reach, false);
    for (int f = 0; f < nf; ++f)
      if (dist[f] > reach) fuzzy[f] = 0;
  }
  if (guard) {  // faces near a stroke of their own (propagated) label are sure
    std::vector<int> scribbled(mesh.num_vertices(), -1);
    for (size_t i = 0; i < strokes->vertices.size(); ++i) scribbled[strokes->vertices[i]] = strokes->labels[i];
    std::vector<double> dist(nf, std::numeric_limits<double>::infinity());
    Queue queue;
    for (int f = 0; f < nf; ++f)
      for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1]; ++q)
        if (face_labels[f] >= 0 && scribbled[mesh.face_vertices[q]] == face_labels[f] && dist[f] > 0)
          dist[f] = 0, queue.push({0.0, f});
    const double radius = options.stroke_guard * std::sqrt(total_area);
    spread(dist, queue, radius, true);
    for (int f = 0; f < nf; ++f)
      if (dist[f] <= radius) fuzzy[f] = 0;
  }
  std::vector<int> group;  // per vertex: its stroke (a root vertex) when constrained, else -1
  if (strokes && (options.keep_corrected_pairs || corrected)) group = stroke_groups(mesh.num_vertices(), topo, *strokes);
  if (strokes && options.keep_corrected_pairs) {  // labels drawn with several strokes: their pairs keep their border
    std::vector<int> groups(K, 0);
    for (size_t i = 0; i < strokes->vertices.size(); ++i)
      if (group[strokes->vertices[i]] == strokes->vertices[i]) ++groups[strokes->labels[i]];
    for (int f = 0; f < nf; ++f)
      if (fuzzy[f] && (groups[first_label[f]] > 1 || groups[second_label[f]] > 1)) fuzzy[f] = 0;
  }
  const bool in_order = options.corrections_in_order;
  if (corrected && (in_order ? strokes->strokes.size() : corrections.size()) == strokes->vertices.size()) {
    // A stroke's order (corrections_in_order): the first (in drawing order) of its vertices'
    // strokes. Its seeds: the faces of its own label (as propagated) holding one of its vertices.
    const int nv = mesh.num_vertices();
    std::vector<int> order(nv, std::numeric_limits<int>::max()), label_of(nv, -1);
    std::vector<char> correction(nv, 0), label_corrected(K, 0);
    for (size_t i = 0; i < strokes->vertices.size(); ++i) {
      const int r = group[strokes->vertices[i]];
      if (in_order) order[r] = std::min(order[r], strokes->strokes[i]);
      else if (corrections[i]) correction[r] = 1;
      label_of[strokes->vertices[i]] = strokes->labels[i];
    }
    std::vector<std::pair<int, int>> seeds;  // (face, stroke root)
    for (int f = 0; f < nf; ++f)
      for (int q = mesh.face_offsets[f]; q < mesh.face_offsets[f + 1]; ++q) {
        const int v = mesh.face_vertices[q];
        if (group[v] >= 0 && face_labels[f] >= 0 && label_of[v] == face_labels[f]) seeds.emplace_back(f, group[v]);
      }
    // Regions: connected faces of one (propagated) label. In order, a stroke is a correction
    // where a region it seeds holds an earlier stroke of its label.
    std::vector<int> region(nf);
    for (int f = 0; f < nf; ++f) region[f] = f;
    auto root = [&](int f) {
      while (region[f] != f) f = region[f] = region[region[f]];
      return f;
    };
    for (size_t e = 0; e < ne; ++e)
      if (dual_f[e] >= 0 && face_labels[dual_f[e]] >= 0 && face_labels[dual_f[e]] == face_labels[dual_g[e]])
        region[root(dual_f[e])] = root(dual_g[e]);
    if (in_order) {
      std::vector<int> region_first(nf, std::numeric_limits<int>::max());
      for (const auto& [f, r] : seeds) region_first[root(f)] = std::min(region_first[root(f)], order[r]);
      for (const auto& [f, r] : seeds)
        if (region_first[root(f)] < order[r]) correction[r] = 1;
    }
    for (const auto& [f, r] : seeds)
      if (correction[r]) label_corrected[face_labels[f]] = 1;
    if (options.keep_corrections == RefinementOptions::Corrections::region) {  // all strokes of a corrected region
      std::vector<char> region_corrected(nf, 0);
      for (const auto& [f, r] : seeds)
        if (correction[r]) region_corrected[root(f)] = 1;
      for (const auto& [f, r] : seeds)
        if (region_corrected[root(f)]) correction[r] = 1;
    }
    // Per corrected label L: each face of L or of a band of L goes to its nearest stroke of L
    // (along face centroids, through such faces); band faces a correction holds keep their label.
    std::vector<double> dist(nf, std::numeric_limits<double>::infinity());
    std::vector<int> owner(nf, -1), touched;
    std::vector<char> kept(nf, 0);
    for (int L = 0; L < K; ++L) {
      if (!label_corrected[L]) continue;
      auto allowed = [&](int g) {
        return face_labels[g] == L || (fuzzy[g] && (first_label[g] == L || second_label[g] == L));
      };
      Queue queue;
      for (const auto& [f, r] : seeds)
        if (face_labels[f] == L && dist[f] > 0) dist[f] = 0, owner[f] = r, touched.push_back(f), queue.push({0.0, f});
      while (!queue.empty()) {
        const auto [d0, f] = queue.top();
        queue.pop();
        if (d0 > dist[f]) continue;
        if (fuzzy[f] && correction[owner[f]]) kept[f] = 1;
        for (int i = adj_offset[f]; i < adj_offset[f + 1]; ++i) {
          const int g = adj_face[i];
          if (!allowed(g)) continue;
          const double nd = d0 + (centroid[f] - centroid[g]).norm();
          if (nd < dist[g]) {
            if (!std::isfinite(dist[g])) touched.push_back(g);
            dist[g] = nd, owner[g] = owner[f], queue.push({nd, g});
          }
        }
      }
      for (int f : touched) dist[f] = std::numeric_limits<double>::infinity(), owner[f] = -1;
      touched.clear();
    }
    for (int f = 0; f < nf; ++f)
      if (kept[f]) fuzzy[f] = 0;
  }
  // Per pair of labels (a, b), a < b: its fuzzy faces, in face order.
  auto pair_of = [&](int f) { return std::min(first_label[f], second_label[f]) * K + std::max(first_label[f], second_label[f]); };
  std::vector<int> pair_offset(size_t(K) * K + 1, 0);
  for (int f = 0; f < nf; ++f)
    if (fuzzy[f]) ++pair_offset[pair_of(f) + 1];
  for (size_t p = 0; p + 1 < pair_offset.size(); ++p) pair_offset[p + 1] += pair_offset[p];
  std::vector<int> band(pair_offset.back());
  {
    std::vector<int> fill(pair_offset.begin(), pair_offset.end() - 1);
    for (int f = 0; f < nf; ++f)
      if (fuzzy[f]) band[fill[pair_of(f)]++] = f;
  }
  // A pair is cut only where its band touches sure faces of both labels. Each connected component
  // of a pair's band (through dual edges between its faces) is cut on its own: components share
  // only the terminals, so the minimum cut of the whole is the union of theirs.
  const double big = 1e30;
  // A band face's neighbour outside its pair's band: +1 a sure a face (source), -1 a sure b face
  // (sink), 0 neither (another pair's band gives no terminal).
  auto sure_terminal = [&](int other, int a, int b) {
    if (fuzzy[other]) return 0;
    return face_labels[other] == a ? 1 : face_labels[other] == b ? -1 : 0;
  };
  std::vector<std::array<int, 3>> components;  // pair, first and end index into `comp_faces`
  std::vector<int> comp_faces;
  comp_faces.reserve(band.size());
  std::vector<char> seen(nf, 0);
  for (int a = 0; a < K; ++a)
    for (int b = a + 1; b < K; ++b) {
      const int p = a * K + b;
      bool touches_a = false, touches_b = false;
      for (int i = pair_offset[p]; i < pair_offset[p + 1]; ++i)
        for (int j = adj_offset[band[i]]; j < adj_offset[band[i] + 1]; ++j) {
          const int g = adj_face[j];
          if (fuzzy[g] && pair_of(g) == p) continue;
          const int t = sure_terminal(g, a, b);
          touches_a = touches_a || t > 0, touches_b = touches_b || t < 0;
        }
      if (!touches_a || !touches_b) continue;
      for (int i = pair_offset[p]; i < pair_offset[p + 1]; ++i) {
        if (seen[band[i]]) continue;
        const int start = static_cast<int>(comp_faces.size());
        comp_faces.push_back(band[i]);
        seen[band[i]] = 1;
        for (size_t q = start; q < comp_faces.size(); ++q)
          for (int j = adj_offset[comp_faces[q]]; j < adj_offset[comp_faces[q] + 1]; ++j) {
            const int g = adj_face[j];
            if (fuzzy[g] && pair_of(g) == p && !seen[g]) seen[g] = 1, comp_faces.push_back(g);
          }
        std::sort(comp_faces.begin() + start, comp_faces.end());
        components.push_back({p, start, static_cast<int>(comp_faces.size())});
      }
    }
  std::vector<int> out = face_labels;
  std::vector<int> node(nf, -1);  // a face's index in its component
  for (const auto& c : components)
    for (int i = c[1]; i < c[2]; ++i) node[comp_faces[i]] = i - c[1];
  tbb::parallel_for(size_t(0), components.size(), [&](size_t ci) {
    const int p = components[ci][0], a = p / K, b = p % K;
    const int* faces = comp_faces.data() + components[ci][1];
    const int n = components[ci][2] - components[ci][1], source = n, sink = n + 1;
    auto inside = [&](int g) { return fuzzy[g] && pair_of(g) == p; };
    // Terminal capacities: sure neighbours of either label (uncuttable), and the data term.
    std::vector<double> to_source(n, 0.0), to_sink(n, 0.0);
    std::vector<char> has_source(n, 0), has_sink(n, 0);
    for (int i = 0; i < n; ++i) {
      const int f = faces[i];
      for (int j = adj_offset[f]; j < adj_offset[f + 1]; ++j) {
        const int g = adj_face[j];
        if (inside(g)) continue;
        const int t = sure_terminal(g, a, b);
        if (t > 0) to_source[i] += big, has_source[i] = 1;
        else if (t < 0) to_sink[i] += big, has_sink[i] = 1;
      }
      if (options.data > 0) {
        const double w = options.data * unit * area[f] * margin[f];
        if (first_label[f] == a) to_source[i] += w, has_source[i] = 1;
        else to_sink[i] += w, has_sink[i] = 1;
      }
    }
    // Faces connected to no terminal keep their labels (only possible without the data term:
    // then a component touching no sure face is left as it is).
    bool reached = false;
    for (int i = 0; i < n && !reached; ++i) reached = has_source[i] || has_sink[i];
    if (!reached) return;
    Network net;
    net.n = n + 2;
    net.offset.assign(n + 3, 0);
    for (int i = 0; i < n; ++i) {
      for (int j = adj_offset[faces[i]]; j < adj_offset[faces[i] + 1]; ++j) net.offset[i + 1] += inside(adj_face[j]);
      if (has_source[i]) ++net.offset[i + 1], ++net.offset[source + 1];
      if (has_sink[i]) ++net.offset[i + 1], ++net.offset[sink + 1];
    }
    for (int u = 0; u < n + 2; ++u) net.offset[u + 1] += net.offset[u];
    const int arcs = net.offset[n + 2];
    net.head.resize(arcs), net.reverse.resize(arcs), net.capacity.resize(arcs);
    std::vector<int> fill(net.offset.begin(), net.offset.end() - 1);
    auto add = [&](int u, int v, double cu, double cv) {  // u → v (cu) paired with v → u (cv)
      const int x = fill[u]++, y = fill[v]++;
      net.head[x] = v, net.capacity[x] = cu, net.reverse[x] = y;
      net.head[y] = u, net.capacity[y] = cv, net.reverse[y] = x;
    };
    for (int i = 0; i < n; ++i) {
      for (int j = adj_offset[faces[i]]; j < adj_offset[faces[i] + 1]; ++j) {
        const int g = adj_face[j];
        if (inside(g) && node[g] > i) add(i, node[g], adj_cost[j], adj_cost[j]);
      }
      if (has_source[i]) add(source, i, to_source[i], 0.0);
      if (has_sink[i]) add(i, sink, to_sink[i], 0.0);
    }
    const std::vector<char> side = source_side(net, source, sink);
    for (int i = 0; i < n; ++i) out[faces[i]] = side[i] ? a : b;
  });
  return out;
}

}  // namespace polychrome
