// polychrome — the minima rule's edge factors (see minima_rule.h).
#include "polychrome/propagation/minima_rule.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <tbb/parallel_for.h>

#include "polychrome/error.h"

namespace polychrome {

std::vector<double> negative_minima(const Mesh& mesh, const Topology& topo, const Curvature& c) {
  const int nv = mesh.num_vertices();
  if (c.k1.size() != size_t(nv) || c.k2.size() != size_t(nv) || c.d1.size() != size_t(nv) || c.d2.size() != size_t(nv))
    throw InputError("propagation/minima_rule", "curvature", "not one value per vertex");
  auto kmin = [&](int v) { return std::min(c.k1[v], c.k2[v]); };
  std::vector<double> m(nv, 0.0);
  tbb::parallel_for(0, nv, [&](int v) {
    const double k = kmin(v);
    if (!(k < 0)) return;
    const Vec3& dir = c.k1[v] <= c.k2[v] ? c.d1[v] : c.d2[v];
    // The neighbours most nearly along +dir and −dir.
    int plus = -1, minus = -1;
    double best_plus = 0, best_minus = 0;
    for (int r = topo.ring_offset[v]; r < topo.ring_offset[v + 1]; ++r) {
      const int u = topo.ring_vertex[r];
      const Vec3 e = mesh.positions[u] - mesh.positions[v];
      const double len = e.norm();
      if (!(len > 0)) continue;
      const double cosine = e.dot(dir) / len;
      if (cosine > best_plus) best_plus = cosine, plus = u;
      if (-cosine > best_minus) best_minus = -cosine, minus = u;
    }
    if ((plus < 0 || k <= kmin(plus)) && (minus < 0 || k <= kmin(minus)) && (plus >= 0 || minus >= 0)) m[v] = -k;
  });
  return m;
}

std::vector<double> minima_factors(const Mesh& mesh, const Topology& topo, const Curvature& curvature,
                                   const MinimaOptions& options) {
  if (!(options.strength >= 0 && std::isfinite(options.strength)))
    throw InputError("propagation/minima_rule", "options.strength", "must be >= 0 and finite");
  if (!(options.across >= 0 && options.across <= 1))
    throw InputError("propagation/minima_rule", "options.across", "must be in [0, 1]");
  std::vector<double> f(topo.edges.size(), 1.0);
  if (options.strength == 0) return f;
  const std::vector<double> m = negative_minima(mesh, topo, curvature);
  double mean = 0;
  int n = 0;
  for (double x : m)
    if (x > 0) mean += x, ++n;
  if (n == 0) return f;
  mean /= n;
  // The share of m_v that edge (v, u) counts: (1 − across) + across · cos² of the angle between
  // the edge's tangential part at v and v's k_min direction (1 where that part vanishes).
  auto share = [&](int v, int u) {
    if (options.across == 0 || m[v] == 0) return 1.0;
    const Vec3& dir = curvature.k1[v] <= curvature.k2[v] ? curvature.d1[v] : curvature.d2[v];
    const Vec3 n = curvature.d1[v].cross(curvature.d2[v]);
    const Vec3 e = mesh.positions[u] - mesh.positions[v];
    const double nn = n.squaredNorm();
    const Vec3 et = nn > 0 ? Vec3(e - (e.dot(n) / nn) * n) : e;
    const double len2 = et.squaredNorm(), dn2 = dir.squaredNorm();
    if (!(len2 > 0) || !(dn2 > 0)) return 1.0;
    const double c = et.dot(dir);
    return (1 - options.across) + options.across * std::min(1.0, c * c / (len2 * dn2));
  };
  tbb::parallel_for(size_t(0), f.size(), [&](size_t e) {
    const int a = topo.edges[e][0], b = topo.edges[e][1];
    f[e] = std::exp(-options.strength * (share(a, b) * m[a] + share(b, a) * m[b]) / (2 * mean));
  });
  return f;
}

}  // namespace polychrome
