#include "polychrome/geometry/normals.h"

#include <tbb/parallel_for.h>

#include "checks.h"

namespace polychrome {

std::vector<Vec3> vertex_normals(const Mesh& mesh, const Topology& topo) {
  detail::check_mesh_topology(mesh, topo, "geometry/normals");
  const int nv = mesh.num_vertices();
  std::vector<Vec3> normals(nv);
  // Gather per vertex over its triangles: race-free, deterministic.
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 2048), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      Vec3 max_sum = Vec3::Zero(), area_sum = Vec3::Zero();
      for (int i = topo.vertex_triangle_offset[v]; i < topo.vertex_triangle_offset[v + 1]; ++i) {
        const Tri& tri = mesh.triangles[topo.vertex_triangles[i]];
        const int j = detail::corner_of(tri, v);
        const Vec3& p = mesh.positions[tri[j]];
        const Vec3 a = mesh.positions[tri[(j + 1) % 3]] - p, b = mesh.positions[tri[(j + 2) % 3]] - p;
        const Vec3 n = a.cross(b);  // same as (p1 - p0) x (p2 - p0) for every corner
        area_sum += n;
        const double la = a.squaredNorm(), lb = b.squaredNorm();
        if (la > 0 && lb > 0) max_sum += n / (la * lb);
      }
      const double nm = max_sum.norm(), na = area_sum.norm();
      if (std::isfinite(nm) && nm > 0 && max_sum.allFinite())
        normals[v] = max_sum / nm;
      else if (std::isfinite(na) && na > 0)
        normals[v] = area_sum / na;
      else
        normals[v] = Vec3(0, 0, 1);
    }
  });
  return normals;
}

}  // namespace polychrome
