// polychrome — the shape diameter function and its edge factor (see shape_diameter.h).
#include "polychrome/descriptors/shape_diameter.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polychrome/error.h"

namespace polychrome {

namespace {

constexpr const char* kWhere = "descriptors/shape_diameter";
constexpr double kGoldenAngle = 2.399963229728653;  // π (3 − √5): an even spiral over the cone

using K = CGAL::Simple_cartesian<double>;
using TriangleIter = std::vector<K::Triangle_3>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, TriangleIter>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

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
  // The tree over the non-degenerate triangles; ids maps a tree triangle to the mesh's.
  std::vector<K::Triangle_3> tris;
  std::vector<int> ids;
  tris.reserve(mesh.triangles.size());
  ids.reserve(mesh.triangles.size());
  auto point = [&](int v) { const Vec3& p = mesh.positions[v]; return K::Point_3(p.x(), p.y(), p.z()); };
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Tri& x = mesh.triangles[t];
    K::Triangle_3 tri(point(x[0]), point(x[1]), point(x[2]));
    if (tri.is_degenerate()) continue;
    tris.push_back(tri);
    ids.push_back(t);
  }
  if (tris.empty()) return sdf;
  Tree tree(tris.cbegin(), tris.cend());
  tree.build();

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
      auto skip = [&](TriangleIter it) {
        const int t = ids[static_cast<size_t>(it - tris.cbegin())];
        return std::find(own_begin, own_end, t) != own_end;
      };
      const K::Point_3 origin = point(v);
      hits.clear();
      for (const Vec3& c : cone) {
        const Vec3 d = c.x() * u + c.y() * w + c.z() * axis;
        const auto hit = tree.first_intersection(K::Ray_3(origin, K::Vector_3(d.x(), d.y(), d.z())), skip);
        if (!hit) continue;
        const K::Point_3* p = boost::get<K::Point_3>(&hit->first);
        if (!p) continue;  // a ray along a triangle's plane
        const double t = std::sqrt(CGAL::squared_distance(origin, *p));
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
  for (int pass = 0; pass < options.smoothing_passes; ++pass) {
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
  if (!(mean > 0)) return f;
  for (size_t e = 0; e < ne; ++e) f[e] = std::exp(-options.strength * std::max(0.0, d[e] / mean - options.threshold));
  return f;
}

}  // namespace polychrome
