// polychrome — label margins and uncertain regions (see label_margin.h).
#include "polychrome/propagation/label_margin.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "polychrome/error.h"
#include "polychrome/geometry/point_areas.h"

namespace polychrome {

namespace {
constexpr const char* kWhere = "propagation/label_margin";
}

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
  // Connected components of uncertain vertices (breadth first over the one-rings).
  std::vector<char> uncertain(nv, 0);
  for (int v = 0; v < nv; ++v) uncertain[v] = std::isfinite(out.margin[v]) && out.margin[v] < options.threshold;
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
        if (uncertain[w] && comp[w] < 0) comp[w] = seed, queue.push_back(w);
      }
    }
    Vec3 centroid = Vec3::Zero();
    for (int v : r.vertices) {
      r.area += area[v];
      centroid += area[v] * mesh.positions[v];
      r.min_margin = std::min(r.min_margin, out.margin[v]);
    }
    if (r.area < options.min_area_fraction * colored_area || !(r.area > 0)) continue;
    centroid /= r.area;
    double best = INFINITY;
    for (int v : r.vertices) {
      const double d = (mesh.positions[v] - centroid).squaredNorm();
      if (d < best) best = d, r.center_vertex = v;
    }
    r.center = mesh.positions[r.center_vertex];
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
