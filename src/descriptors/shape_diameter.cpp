// polychrome — the shape diameter function and its edge factor (see shape_diameter.h).
#include "polychrome/descriptors/shape_diameter.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polychrome/error.h"

namespace polychrome {

namespace {

constexpr const char* kWhere = "descriptors/shape_diameter";
constexpr double kGoldenAngle = 2.399963229728653;  // π (3 − √5): an even spiral over the cone
constexpr int kLeafSize = 4;
/// Extra smoothing passes for a sampled SDF stop here (the cost stays linear in the mesh size).
constexpr int kMaxExtraPasses = 40;

/// A bounding volume hierarchy over the triangles for first-hit ray queries (median splits of
/// the centroids along the longest axis; Möller–Trumbore ray-triangle tests).
class RayTree {
 public:
  explicit RayTree(const Mesh& mesh) {
    const int nt = mesh.num_triangles();
    order_.resize(nt);
    std::vector<Vec3> centroid(nt);
    for (int t = 0; t < nt; ++t) {
      order_[t] = t;
      const Tri& x = mesh.triangles[t];
      centroid[t] = (mesh.positions[x[0]] + mesh.positions[x[1]] + mesh.positions[x[2]]) / 3.0;
    }
    v0_.resize(nt), e1_.resize(nt), e2_.resize(nt);
    for (int t = 0; t < nt; ++t) {
      const Tri& x = mesh.triangles[t];
      v0_[t] = mesh.positions[x[0]];
      e1_[t] = mesh.positions[x[1]] - mesh.positions[x[0]];
      e2_[t] = mesh.positions[x[2]] - mesh.positions[x[0]];
    }
    if (nt == 0) return;
    nodes_.reserve(2 * (nt / kLeafSize + 1));
    nodes_.emplace_back();
    build(0, 0, nt, centroid);
  }

  /// The distance to the first triangle hit along origin + t·dir (t > 0, dir unit) that skip(t)
  /// does not reject; a negative value when none is hit.
  template <class Skip>
  double first_hit(const Vec3& origin, const Vec3& dir, const Skip& skip) const {
    if (nodes_.empty()) return -1;
    const Vec3 inv(1.0 / dir.x(), 1.0 / dir.y(), 1.0 / dir.z());
    double best = INFINITY;
    int stack[64], top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      if (!(box_entry(n, origin, inv) < best)) continue;
      if (n.count > 0) {
        for (int k = n.first; k < n.first + n.count; ++k) {
          const int t = order_[k];
          const double h = hit(t, origin, dir);
          if (h > 0 && h < best && !skip(t)) best = h;
        }
        continue;
      }
      const double a = box_entry(nodes_[n.first], origin, inv), b = box_entry(nodes_[n.first + 1], origin, inv);
      if (top + 2 > 64) continue;  // deeper than any median-split tree of 2^60 triangles
      if (a < b) stack[top++] = n.first + 1, stack[top++] = n.first;  // the nearer child first
      else stack[top++] = n.first, stack[top++] = n.first + 1;
    }
    return std::isfinite(best) ? best : -1;
  }

 private:
  struct Node {
    Vec3 lo, hi;
    int first = 0;  ///< leaf: the first entry of order_; inner: the left child (right = first + 1)
    int count = 0;  ///< leaf: the number of triangles; inner: 0
  };

  void build(int node, int begin, int end, const std::vector<Vec3>& centroid) {
    Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY), clo = lo, chi = hi;
    for (int k = begin; k < end; ++k) {
      const int t = order_[k];
      for (const Vec3& p : {v0_[t], Vec3(v0_[t] + e1_[t]), Vec3(v0_[t] + e2_[t])}) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      clo = clo.cwiseMin(centroid[t]), chi = chi.cwiseMax(centroid[t]);
    }
    nodes_[node].lo = lo, nodes_[node].hi = hi;
    int axis;
    const double extent = (chi - clo).maxCoeff(&axis);
    if (end - begin <= kLeafSize || !(extent > 0)) {
      nodes_[node].first = begin, nodes_[node].count = end - begin;
      return;
    }
    const int mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](int a, int b) { return centroid[a][axis] < centroid[b][axis]; });
    const int left = static_cast<int>(nodes_.size());
    nodes_.emplace_back(), nodes_.emplace_back();
    nodes_[node].first = left, nodes_[node].count = 0;
    build(left, begin, mid, centroid);
    build(left + 1, mid, end, centroid);
  }

  /// Where the ray enters the node's box (0 when it starts inside), INFINITY when it misses it.
  static double box_entry(const Node& n, const Vec3& o, const Vec3& inv) {
    double t0 = 0, t1 = INFINITY;
    for (int i = 0; i < 3; ++i) {
      double a = (n.lo[i] - o[i]) * inv[i], b = (n.hi[i] - o[i]) * inv[i];
      if (a > b) std::swap(a, b);
      if (std::isnan(a) || std::isnan(b)) {  // a direction component of 0 with the origin on a face
        if (o[i] < n.lo[i] || o[i] > n.hi[i]) return INFINITY;
        continue;
      }
      t0 = std::max(t0, a), t1 = std::min(t1, b);
      if (t0 > t1) return INFINITY;
    }
    return t0;
  }

  /// Möller–Trumbore: the ray parameter of the hit with triangle t, or −1.
  double hit(int t, const Vec3& o, const Vec3& d) const {
    const Vec3 p = d.cross(e2_[t]);
    const double det = e1_[t].dot(p);
    if (det == 0 || !std::isfinite(det)) return -1;
    const double inv = 1.0 / det;
    const Vec3 s = o - v0_[t];
    const double u = s.dot(p) * inv;
    if (u < 0 || u > 1) return -1;
    const Vec3 q = s.cross(e1_[t]);
    const double v = d.dot(q) * inv;
    if (v < 0 || u + v > 1) return -1;
    return e2_[t].dot(q) * inv;
  }

  std::vector<Node> nodes_;
  std::vector<int> order_;
  std::vector<Vec3> v0_, e1_, e2_;
};

void check(const Mesh& mesh, const std::vector<Vec3>& normals, const ShapeDiameterOptions& o) {
  if (normals.size() != mesh.positions.size())
    throw InputError(kWhere, "normals", std::to_string(normals.size()) + " for " + std::to_string(mesh.positions.size()) + " vertices");
  if (o.rays < 1) throw InputError(kWhere, "options.rays", "must be >= 1");
  if (!(o.cone_angle_deg >= 0 && o.cone_angle_deg < 90)) throw InputError(kWhere, "options.cone_angle_deg", "must be in [0, 90)");
  if (o.max_samples < 1) throw InputError(kWhere, "options.max_samples", "must be >= 1");
  if (o.smoothing_passes < 0) throw InputError(kWhere, "options.smoothing_passes", "must be >= 0");
}

/// The cone's directions in a local frame whose z axis is the cone's axis.
std::vector<Vec3> cone_directions(int rays, double half_angle) {
  std::vector<Vec3> d(rays);
  const double cmin = std::cos(half_angle);
  for (int i = 0; i < rays; ++i) {
    const double z = rays == 1 ? 1.0 : 1.0 - (i + 0.5) / rays * (1.0 - cmin);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = i * kGoldenAngle;
    d[i] = Vec3(r * std::cos(phi), r * std::sin(phi), z);
  }
  return d;
}

}  // namespace

std::vector<double> shape_diameter(const Mesh& mesh, const Topology& topo, const std::vector<Vec3>& normals,
                                   const ShapeDiameterOptions& options) {
  check(mesh, normals, options);
  const int nv = mesh.num_vertices();
  std::vector<double> sdf(nv, 0.0);
  if (nv == 0) return sdf;
  if (mesh.triangles.empty()) return sdf;
  const RayTree tree(mesh);

  const int stride = (nv + options.max_samples - 1) / options.max_samples;
  const std::vector<Vec3> cone = cone_directions(options.rays, options.cone_angle_deg * M_PI / 180.0);
  std::vector<char> valid(nv, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, (nv + stride - 1) / stride, 64), [&](const tbb::blocked_range<int>& r) {
    std::vector<double> hits;
    for (int s = r.begin(); s < r.end(); ++s) {
      const int v = s * stride;
      const Vec3 axis = -normals[v];
      if (!(axis.squaredNorm() > 0.5)) continue;  // no normal (isolated or degenerate vertex)
      const Vec3 u = axis.unitOrthogonal(), w = axis.cross(u);
      const int* own_begin = topo.vertex_triangles.data() + topo.vertex_triangle_offset[v];
      const int* own_end = topo.vertex_triangles.data() + topo.vertex_triangle_offset[v + 1];
      auto skip = [&](int t) { return std::find(own_begin, own_end, t) != own_end; };
      const Vec3& origin = mesh.positions[v];
      hits.clear();
      for (const Vec3& c : cone) {
        const double t = tree.first_hit(origin, (c.x() * u + c.y() * w + c.z() * axis).normalized(), skip);
        if (t > 0) hits.push_back(t);
      }
      if (hits.empty()) continue;
      const size_t mid = hits.size() / 2;
      std::nth_element(hits.begin(), hits.begin() + mid, hits.end());
      sdf[v] = hits[mid];
      valid[v] = 1;
    }
  });

  // Vertices without a value take the nearest valued one's (breadth-first over the edges).
  std::vector<int> queue;
  queue.reserve(nv);
  for (int v = 0; v < nv; ++v)
    if (valid[v]) queue.push_back(v);
  if (queue.empty()) return std::vector<double>(nv, 0.0);
  for (size_t q = 0; q < queue.size(); ++q) {
    const int v = queue[q];
    for (int r = topo.ring_offset[v]; r < topo.ring_offset[v + 1]; ++r) {
      const int u = topo.ring_vertex[r];
      if (valid[u]) continue;
      valid[u] = 1, sdf[u] = sdf[v];
      queue.push_back(u);
    }
  }
  // Smoothing in log space (Jacobi passes of the one-ring mean, the vertex counted once).
  std::vector<double> L(nv, 0.0), next(nv);
  for (int v = 0; v < nv; ++v) L[v] = valid[v] && sdf[v] > 0 ? std::log(sdf[v]) : 0.0;
  // A sampled vertex's value covers about `stride` vertices around it: diffusion over as many more
  // passes smooths the steps between those patches.
  const int passes = options.smoothing_passes + (stride > 1 ? std::min(2 * stride, kMaxExtraPasses) : 0);
  for (int pass = 0; pass < passes; ++pass) {
    tbb::parallel_for(tbb::blocked_range<int>(0, nv, 16384), [&](const tbb::blocked_range<int>& r) {
      for (int v = r.begin(); v < r.end(); ++v) {
        if (!valid[v]) {
          next[v] = L[v];
          continue;
        }
        double sum = L[v];
        int n = 1;
        for (int k = topo.ring_offset[v]; k < topo.ring_offset[v + 1]; ++k)
          if (valid[topo.ring_vertex[k]]) sum += L[topo.ring_vertex[k]], ++n;
        next[v] = sum / n;
      }
    });
    L.swap(next);
  }
  for (int v = 0; v < nv; ++v) sdf[v] = valid[v] ? std::exp(L[v]) : 0.0;
  return sdf;
}

std::vector<double> shape_diameter_factors(const Topology& topo, const std::vector<double>& sdf,
                                           const ShapeDiameterOptions& options) {
  if (!(options.strength >= 0 && std::isfinite(options.strength)))
    throw InputError(kWhere, "options.strength", "must be >= 0 and finite");
  if (!(options.threshold >= 0 && std::isfinite(options.threshold)))
    throw InputError(kWhere, "options.threshold", "must be >= 0 and finite");
  const size_t ne = topo.edges.size();
  std::vector<double> f(ne, 1.0);
  if (options.strength == 0) return f;
  std::vector<double> d(ne, 0.0);
  double mean = 0;
  for (size_t e = 0; e < ne; ++e) {
    const int a = topo.edges[e][0], b = topo.edges[e][1];
    if (static_cast<size_t>(std::max(a, b)) >= sdf.size())
      throw InputError(kWhere, "sdf", std::to_string(sdf.size()) + " values: edge " + std::to_string(e) + " has no value");
    if (sdf[a] > 0 && sdf[b] > 0) d[e] = std::abs(std::log(sdf[a]) - std::log(sdf[b]));
    mean += d[e];
  }
  if (ne) mean /= static_cast<double>(ne);
  if (options.given_mean > 0) mean = options.given_mean;
  if (!(mean > 0)) return f;
  for (size_t e = 0; e < ne; ++e) f[e] = std::exp(-options.strength * std::max(0.0, d[e] / mean - options.threshold));
  return f;
}

double shape_diameter_mean_difference(const Topology& topo, const std::vector<double>& sdf) {
  double mean = 0;
  for (const auto& e : topo.edges) {
    if (static_cast<size_t>(std::max(e[0], e[1])) >= sdf.size())
      throw InputError(kWhere, "sdf", std::to_string(sdf.size()) + " values for an edge beyond them");
    if (sdf[e[0]] > 0 && sdf[e[1]] > 0) mean += std::abs(std::log(sdf[e[0]]) - std::log(sdf[e[1]]));
  }
  return topo.edges.empty() ? 0.0 : mean / static_cast<double>(topo.edges.size());
}

}  // namespace polychrome
