// polychrome — leave-one-out corrections (see correction_strokes.h).
#include "polychrome/propagation/correction_strokes.h"

#include <algorithm>
#include <array>
#include <string>

#include "polychrome/error.h"
#include "../core/union_find.h"

namespace polychrome {

namespace {
constexpr const char* kWhere = "propagation/correction_strokes";

/// The leading label of row v of lp (the first of equal ones), −1 when uncolored.
int leading_label(const LabelProbabilities& lp, int v) {
  if (!lp.colored[v] || lp.num_labels < 1) return -1;
  const double* row = &lp.p[size_t(v) * lp.num_labels];
  int best = 0;
  for (int k = 1; k < lp.num_labels; ++k)
    if (row[k] > row[best]) best = k;
  return best;
}
}  // namespace

std::vector<int> stroke_groups(int num_vertices, const Topology& topo, const Constraints& constraints) {
  const int nv = num_vertices;
  std::vector<int> label_of(nv, -1), parent(nv);
  for (size_t i = 0; i < constraints.vertices.size(); ++i) label_of[constraints.vertices[i]] = constraints.labels[i];
  for (int v = 0; v < nv; ++v) parent[v] = v;
  auto root = [&](int v) { return find_root(parent, v); };
  auto join = [&](int u, int w) {
    if (label_of[u] >= 0 && label_of[u] == label_of[w]) parent[root(u)] = root(w);
  };
  // Joined across an edge, and through a common neighbour (a stroke's faces' closest vertices
  // can be two edges apart): per vertex, the first constrained neighbour of up to two labels
  // seen, which every later constrained neighbour of the same label joins.
  std::vector<std::array<int, 2>> first(nv, {-1, -1});
  auto meet = [&](int x, int u) {
    if (label_of[u] < 0) return;
    for (int& s : first[x]) {
      if (s < 0) return void(s = u);
      if (label_of[s] == label_of[u]) return join(s, u);
    }
  };
  for (const auto& e : topo.edges) join(e[0], e[1]), meet(e[0], e[1]), meet(e[1], e[0]);
  std::vector<int> out(nv, -1);
  for (int v = 0; v < nv; ++v)
    if (label_of[v] >= 0) out[v] = root(v);
  return out;
}

std::vector<char> correction_strokes(const Topology& topo, const Constraints& constraints, const LabelProbabilities& lp,
                                     const SolveWithout& solve_without, const CorrectionOptions& options) {
  const size_t nc = constraints.vertices.size();
  const int K = lp.num_labels;
  const int nv = static_cast<int>(lp.colored.size());
  if (constraints.labels.size() != nc) throw InputError(kWhere, "constraints", "vertices and labels differ in number");
  if (K < 0 || lp.p.size() != size_t(nv) * size_t(K)) throw InputError(kWhere, "probabilities", "sizes do not match");
  for (size_t i = 0; i < nc; ++i)
    if (constraints.vertices[i] < 0 || constraints.vertices[i] >= nv || constraints.labels[i] < 0 ||
        constraints.labels[i] >= K)
      throw InputError(kWhere, "constraint " + std::to_string(i), "vertex or label out of range");
  for (const auto& e : topo.edges)
    if (e[0] < 0 || e[0] >= nv || e[1] < 0 || e[1] >= nv)
      throw InputError(kWhere, "topology", "an edge's vertex is out of range of the probabilities");
  std::vector<char> out(nc, 0);
  if (nc == 0 || !solve_without) return out;
  const std::vector<int> group = stroke_groups(nv, topo, constraints);
  // Strokes per label: only labels with two or more have candidates.
  std::vector<int> strokes_of(K, 0);
  for (size_t i = 0; i < nc; ++i)
    if (group[constraints.vertices[i]] == constraints.vertices[i]) ++strokes_of[constraints.labels[i]];
  bool any = false;
  for (int k = 0; k < K; ++k) any = any || strokes_of[k] > 1;
  if (!any) return out;
  std::vector<char> candidate(nv, 0);  // per stroke root
  for (size_t i = 0; i < nc; ++i)
    if (strokes_of[constraints.labels[i]] > 1) candidate[group[constraints.vertices[i]]] = 1;
  // Per constrained vertex, the region it lies in: connected vertices of one leading label (a
  // constrained vertex leads with its own label); without the region condition, its label's.
  std::vector<int> place(nc), region_of(nv);
  std::vector<int> lead(nv);
  for (int v = 0; v < nv; ++v) lead[v] = leading_label(lp, v);
  if (options.shared_region) {
    std::vector<int> region(nv);
    for (int v = 0; v < nv; ++v) region[v] = v;
    auto root = [&](int v) { return find_root(region, v); };
    for (const auto& e : topo.edges)
      if (lead[e[0]] >= 0 && lead[e[0]] == lead[e[1]]) region[root(e[0])] = root(e[1]);
    for (int v = 0; v < nv; ++v) region_of[v] = lead[v] >= 0 ? root(v) : -1;
    for (size_t i = 0; i < nc; ++i) place[i] = region_of[constraints.vertices[i]];
    // A region holding vertices of two strokes makes both candidates; a stroke alone in its
    // region is none.
    std::vector<int> first(nv, -1);   // per region root: a stroke seen in it
    std::vector<char> shared(nv, 0);  // per region root: two strokes seen
    for (size_t i = 0; i < nc; ++i) {
      const int r = place[i], g = group[constraints.vertices[i]];
      if (first[r] < 0) first[r] = g;
      else if (first[r] != g) shared[r] = 1;
    }
    std::vector<char> in_shared(nv, 0);  // per stroke root
    for (size_t i = 0; i < nc; ++i)
      if (shared[place[i]]) in_shared[group[constraints.vertices[i]]] = 1;
    for (int v = 0; v < nv; ++v) candidate[v] = candidate[v] && in_shared[v];
  } else {
    region_of = lead;
    for (size_t i = 0; i < nc; ++i) place[i] = constraints.labels[i];
  }
  std::vector<int> region_size(nv, 0);
  for (int v = 0; v < nv; ++v)
    if (region_of[v] >= 0) ++region_size[region_of[v]];
  // Per candidate: the solve without it, read at its own vertices and in its region. A
  // correction: it is needed there (without it they take another label) and its region stands
  // without it.
  std::vector<char> correction(nv, 0);  // per stroke root
  std::vector<int> members;
  std::vector<int> vertices, labels;
  vertices.reserve(nc), labels.reserve(nc);
  LabelProbabilities without;
  for (size_t i = 0; i < nc; ++i) {
    const int r = group[constraints.vertices[i]];
    if (r != constraints.vertices[i] || !candidate[r]) continue;  // once per candidate stroke, at its root
    members.clear(), vertices.clear(), labels.clear();
    for (size_t j = 0; j < nc; ++j) {
      if (group[constraints.vertices[j]] == r) members.push_back(static_cast<int>(j));
      else vertices.push_back(constraints.vertices[j]), labels.push_back(constraints.labels[j]);
    }
    if (!solve_without(vertices, labels, &without)) continue;
    if (without.num_labels != K || without.colored.size() != size_t(nv) || without.p.size() != lp.p.size())
      throw InputError(kWhere, "solve without a stroke", "sizes do not match the solve with it");
    int other = 0;
    for (int j : members) other += leading_label(without, constraints.vertices[j]) != constraints.labels[j];
    const bool needed = other > options.share * static_cast<double>(members.size());
    // ... and the region it lies in stands without it: the solve without it still labels most of
    // the region's vertices (its own left out) with its label.
    const int home = place[members[0]], L = constraints.labels[members[0]];
    int kept = 0;
    for (int v = 0; v < nv; ++v) kept += region_of[v] == home && group[v] != r && leading_label(without, v) == L;
    const double stands = static_cast<double>(kept) / std::max<int>(1, region_size[home] - static_cast<int>(members.size()));
    correction[r] = needed && stands > options.stands;
  }
  for (size_t i = 0; i < nc; ++i) out[i] = correction[group[constraints.vertices[i]]];
  return out;
}

}  // namespace polychrome
