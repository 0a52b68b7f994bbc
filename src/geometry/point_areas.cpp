#include "polychrome/geometry/point_areas.h"

#include <tbb/parallel_for.h>

#include "checks.h"

namespace polychrome {

namespace {

// trimesh2 TriMesh_pointareas.cc, with guards for degenerate triangles.
std::array<double, 3> corner_areas(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  const Vec3 e[3] = {p2 - p1, p0 - p2, p1 - p0};  // e[k] opposite corner k
  const double area = 0.5 * e[0].cross(e[1]).norm();
  const double l2[3] = {e[0].squaredNorm(), e[1].squaredNorm(), e[2].squaredNorm()};
  std::array<double, 3> c = {0, 0, 0};
  if (!(area > 0) || !(l2[0] > 0) || !(l2[1] > 0) || !(l2[2] > 0) || !std::isfinite(area)) return c;
  const double ew[3] = {l2[0] * (l2[1] + l2[2] - l2[0]), l2[1] * (l2[2] + l2[0] - l2[1]),
                        l2[2] * (l2[0] + l2[1] - l2[2])};
  for (int k = 0; k < 3; ++k) {
    if (ew[k] > 0) continue;
    // Obtuse (or right) at corner k. Corner j = k+1 gets ⅛ l²_{jk} tan(angle_j), where the edge
    // from j to k is e[k+2]; tan(angle_j) = 2 area / (-(e[k]·e[k+2])) so the part is
    // -¼ l²·area / (e[k]·e[k+2]), as in trimesh2.
    const int j1 = (k + 1) % 3, j2 = (k + 2) % 3;
    const double d1 = e[k].dot(e[j2]), d2 = e[k].dot(e[j1]);
    if (!(d1 < 0) || !(d2 < 0)) return {0, 0, 0};  // only on (near) degenerate triangles
    c[j1] = -0.25 * l2[j2] * area / d1;
    c[j2] = -0.25 * l2[j1] * area / d2;
    c[k] = area - c[j1] - c[j2];
    return c;
  }
  const double scale = 0.5 * area / (ew[0] + ew[1] + ew[2]);
  for (int j = 0; j < 3; ++j) c[j] = scale * (ew[(j + 1) % 3] + ew[(j + 2) % 3]);
  return c;
}

}  // namespace

PointAreas point_areas(const Mesh& mesh, const Topology& topo) {
  detail::check_mesh_topology(mesh, topo, "geometry/point_areas");
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles();
  PointAreas pa;
  pa.corner.resize(nt);
  pa.vertex.assign(nv, 0.0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nt, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int t = r.begin(); t < r.end(); ++t) {
      const Tri& tri = mesh.triangles[t];
      pa.corner[t] = corner_areas(mesh.positions[tri[0]], mesh.positions[tri[1]], mesh.positions[tri[2]]);
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      double a = 0;
      for (int i = topo.vertex_triangle_offset[v]; i < topo.vertex_triangle_offset[v + 1]; ++i) {
        const int t = topo.vertex_triangles[i];
        a += pa.corner[t][detail::corner_of(mesh.triangles[t], v)];
      }
      pa.vertex[v] = a;
    }
  });
  return pa;
}

}  // namespace polychrome
