// polychrome — propagation weights (Eq. 4 and the global variant; see docs/algorithm.md).
#include "polychrome/propagation/weights.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "../numerics/edge_scale.h"
#include "polychrome/error.h"

namespace polychrome {

namespace {

constexpr const char* kWhere = "propagation/weights";

/// Literal weights: below this 1-ring standard deviation of s all neighbours count as alike.
constexpr double kAlikeSigma = 1e-8;
/// The geometric factor g / median g is kept at least this (a cotangent of 0 or below must not
/// remove an edge).
constexpr double kMinGeometricFactor = 1e-3;
/// floor_weights_locally() stops after this many rounds (it needs log(max/median) / log(1/floor)).
constexpr int kMaxFloorRounds = 32;

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

/// The weight scale of a mesh: the median weight, else (more than half the weights are 0) the
/// largest; 0 when every weight is 0.
double weight_scale(const std::vector<double>& w) {
  double m = median_of(w);
  if (!(m > 0)) m = w.empty() ? 0.0 : *std::max_element(w.begin(), w.end());
  return m;
}

/// w ← max(w, relative_floor × the weight scale); every weight 1 when the scale is 0.
void floor_weights(std::vector<double>& w, double relative_floor) {
  const double scale = weight_scale(w);
  if (!(scale > 0) || !std::isfinite(scale)) {
    std::fill(w.begin(), w.end(), 1.0);
    return;
  }
  const double floor = relative_floor * scale;
  for (double& x : w) x = std::max(x, floor);
}

/// The floor of propagation_weights(): w_e ≥ relative_floor × max(the largest weight at either
/// endpoint, the median weight), repeated until it holds for the floored weights too (a floor
/// can raise an endpoint's largest weight; the chain ends after a few rounds as each is
/// relative_floor times smaller). Then no edge vanishes in the row sums of its endpoints.
void floor_weights_locally(const Topology& topo, std::vector<double>& w, double relative_floor) {
  const double median = numerics::median_magnitude(w);
  if (!(median > 0) || !std::isfinite(median)) {
    floor_weights(w, relative_floor);
    return;
  }
  for (int round = 0; round < kMaxFloorRounds; ++round) {
    const std::vector<double> scale = numerics::endpoint_scale(topo, w);
    bool changed = false;
    for (size_t e = 0; e < w.size(); ++e) {
      const double floor = relative_floor * std::max(scale[e], median);
      if (w[e] < floor) w[e] = floor, changed = true;
    }
    if (!changed) break;
  }
}

void check_similarity(const std::vector<double>& s, size_t expected, const char* what) {
  if (s.size() != expected)
    throw InputError(kWhere, what, std::to_string(s.size()) + " values for " + std::to_string(expected) + " edges");
  for (size_t e = 0; e < s.size(); ++e)
    if (!std::isfinite(s[e])) throw InputError(kWhere, std::string(what) + " of edge " + std::to_string(e), "not finite");
}

}  // namespace

std::vector<double> literal_weights(const Topology& topo, const std::vector<double>& s, double sigma_floor) {
  check_similarity(s, topo.edges.size(), "similarity");
  const int nv = static_cast<int>(topo.ring_offset.size()) - 1;
  std::vector<double> k(topo.ring_vertex.size(), 0.0);
  std::vector<double> a;
  for (int i = 0; i < nv; ++i) {
    const int begin = topo.ring_offset[i], end = topo.ring_offset[i + 1], deg = end - begin;
    if (deg == 0) continue;
    double mean = 0;
    for (int r = begin; r < end; ++r) mean += s[topo.ring_edge[r]];
    mean /= deg;
    double var = 0;
    for (int r = begin; r < end; ++r) var += (s[topo.ring_edge[r]] - mean) * (s[topo.ring_edge[r]] - mean);
    double sigma = std::sqrt(var / deg);  // population standard deviation
    if (sigma < kAlikeSigma && sigma_floor < kAlikeSigma) {
      for (int r = begin; r < end; ++r) k[r] = 1.0 / deg;
      continue;
    }
    sigma = std::max(sigma, sigma_floor);
    a.resize(deg);
    double amax = -INFINITY;
    for (int r = begin; r < end; ++r) {
      const double x = s[topo.ring_edge[r]];
      a[r - begin] = x * x / (2 * sigma * sigma);
      amax = std::max(amax, a[r - begin]);
    }
    double sum = 0;
    for (int r = begin; r < end; ++r) sum += (k[r] = std::exp(a[r - begin] - amax));
    for (int r = begin; r < end; ++r) k[r] /= sum;
  }
  return k;
}

std::vector<double> global_weights(const std::vector<double>& s, const std::vector<double>& scale_s, double scale,
                                   double min_weight, double power) {
  const std::vector<double>& ref = scale_s.empty() ? s : scale_s;
  std::vector<double> x(ref.size());
  for (size_t e = 0; e < ref.size(); ++e) x[e] = std::max(0.0, 1.0 - ref[e]);
  double m = median_of(x);
  if (!(m > 0)) {  // most edges alike (s = 1): take the scale from the edges that differ
    std::vector<double> pos;
    for (double v : x)
      if (v > 0) pos.push_back(v);
    m = median_of(pos);
  }
  std::vector<double> w(s.size(), 1.0);
  if (!(m > 0) || !(scale > 0)) return w;  // every s = 1: uniform weights
  const double c = scale * m;
  for (size_t e = 0; e < s.size(); ++e) {
    const double t = std::max(0.0, 1.0 - s[e]) / c;
    w[e] = std::exp(-(power == 2.0 ? t * t : std::pow(t, power)));
  }
  floor_weights(w, min_weight);
  return w;
}

PropagationWeights propagation_weights(const Topology& topo, const std::vector<double>& s,
                                       const WeightOptions& options, const std::vector<double>& scale_s,
                                       const std::vector<double>& geometric) {
  const size_t ne = topo.edges.size();
  check_similarity(s, ne, "similarity");
  if (!scale_s.empty()) check_similarity(scale_s, ne, "scale similarity");
  if (!geometric.empty()) check_similarity(geometric, ne, "geometric weight");
  if (!(options.geometric_power > 0 && std::isfinite(options.geometric_power)))
    throw InputError(kWhere, "geometric_power", "must be positive and finite");
  if (!(options.min_weight > 0 && options.min_weight < 1))
    throw InputError(kWhere, "min_weight", "must be in (0, 1): it keeps every edge of the mesh in the system");
  PropagationWeights out;
  if (options.mode == WeightMode::Literal) {
    out.symmetric = false;
    out.ring = literal_weights(topo, s, options.sigma_floor);
    return out;
  }
  out.symmetric = true;
  out.edge = global_weights(s, scale_s, options.global_scale, options.min_weight, options.global_power);
  if (!geometric.empty()) {
    // Normalize the geometric factor to median 1 and keep it positive, so the similarity
    // term keeps its meaning and the graph stays connected.
    std::vector<double> g = geometric;
    for (double& v : g) v = std::max(v, 0.0);
    double med = median_of(g);
    if (!(med > 0)) med = 1.0;
    for (size_t e = 0; e < ne; ++e) {
      double f = std::max(g[e] / med, kMinGeometricFactor);
      if (options.geometric_power != 1.0) f = std::pow(f, options.geometric_power);
      out.edge[e] *= f;
    }
  }
  floor_weights_locally(topo, out.edge, options.min_weight);
  return out;
}

}  // namespace polychrome
