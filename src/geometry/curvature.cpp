// Rusinkiewicz 2004 as in trimesh2 TriMesh_curvature.cc (need_curvatures, need_dcurv), with
// two deliberate differences: the small SPD systems are solved by Eigen's LDLT (trimesh2 2.13's
// ldltdc fast path reads unfilled entries; docs/algorithm.md §1.7), and the per-vertex averages are
// gathered per vertex over its triangles (race-free under TBB) and normalized by the corner
// areas actually used, so skipped triangles do not shrink a vertex's curvature.
#include "polychrome/geometry/curvature.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <tbb/parallel_for.h>

#include "checks.h"
#include "curvature_frames.h"
#include "polychrome/geometry/point_areas.h"

namespace polychrome {

namespace {

using detail::diagonalize;
using detail::project_curvature;
using detail::project_dcurv;
using detail::solve_spd;

/// A triangle's tangent frame (t, b), normal t × b and the edges' (u, v) coordinates.
struct FaceFrame {
  Vec3 t, b;
  double u[3], v[3];
  bool valid = false;
};

FaceFrame face_frame(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
  FaceFrame f;
  const Vec3 e[3] = {p2 - p1, p0 - p2, p1 - p0};
  const Vec3 n = e[0].cross(e[1]);
  const double lmax2 = std::max({e[0].squaredNorm(), e[1].squaredNorm(), e[2].squaredNorm()});
  // Zero-area or needle triangles carry no usable normal variation.
  if (!(n.norm() > 1e-10 * lmax2) || !std::isfinite(lmax2)) return f;
  f.t = e[0].normalized();
  f.b = n.cross(f.t).normalized();
  for (int j = 0; j < 3; ++j) f.u[j] = e[j].dot(f.t), f.v[j] = e[j].dot(f.b);
  f.valid = f.t.allFinite() && f.b.allFinite();
  return f;
}

FaceFrame frame_of(const Mesh& mesh, int f) {
  const Tri& tri = mesh.triangles[f];
  return face_frame(mesh.positions[tri[0]], mesh.positions[tri[1]], mesh.positions[tri[2]]);
}

/// Fills c.dcurv from (k1, k2, d1, d2) (trimesh2 need_dcurv).
void derivatives(const Mesh& mesh, const Topology& topo, const PointAreas& areas, Curvature& c) {
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles();

  // Per triangle: fit the derivative tensor to the variation of II along the edges.
  std::vector<std::array<double, 4>> face_dc(nt);
  std::vector<char> face_dc_ok(nt, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, nt, 2048), [&](const tbb::blocked_range<int>& r) {
    for (int f = r.begin(); f < r.end(); ++f) {
      const FaceFrame fr = frame_of(mesh, f);
      if (!fr.valid) continue;
      const Tri& tri = mesh.triangles[f];
      double fc[3][3];
      for (int j = 0; j < 3; ++j) {
        const int vj = tri[j];
        project_curvature(c.d1[vj], c.d2[vj], c.k1[vj], 0.0, c.k2[vj], fr.t, fr.b, fc[j][0], fc[j][1], fc[j][2]);
      }
      double suu = 0, suv = 0, svv = 0;
      Eigen::Vector4d m = Eigen::Vector4d::Zero();
      for (int j = 0; j < 3; ++j) {
        const int head = (j + 2) % 3, tail = (j + 1) % 3;
        const double dL = fc[head][0] - fc[tail][0], dM = fc[head][1] - fc[tail][1], dN = fc[head][2] - fc[tail][2];
        const double u = fr.u[j], v = fr.v[j];
        suu += u * u, suv += u * v, svv += v * v;
        m[0] += u * dL;
        m[1] += v * dL + 2.0 * u * dM;
        m[2] += 2.0 * v * dM + u * dN;
        m[3] += v * dN;
      }
      Eigen::Matrix4d w;
      w << suu, suv, 0, 0, suv, 2 * suu + svv, 2 * suv, 0, 0, 2 * suv, suu + 2 * svv, suv, 0, 0, suv, svv;
      Eigen::Vector4d x;
      if (!solve_spd<4>(w, m, x)) continue;
      face_dc[f] = {x[0], x[1], x[2], x[3]};
      face_dc_ok[f] = 1;
    }
  });
  c.dcurv.assign(nv, {0, 0, 0, 0});
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 1024), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      std::array<double, 4> acc = {0, 0, 0, 0};
      double wsum = 0;
      for (int i = topo.vertex_triangle_offset[v]; i < topo.vertex_triangle_offset[v + 1]; ++i) {
        const int f = topo.vertex_triangles[i];
        if (!face_dc_ok[f]) continue;
        const double wt = areas.corner[f][detail::corner_of(mesh.triangles[f], v)];
        if (!(wt > 0)) continue;
        const FaceFrame fr = frame_of(mesh, f);
        const auto d = project_dcurv(fr.t, fr.b, face_dc[f], c.d1[v], c.d2[v]);
        for (int k = 0; k < 4; ++k) acc[k] += wt * d[k];
        wsum += wt;
      }
      if (wsum > 0)
        for (double& a : acc) a /= wsum;
      const bool finite = std::isfinite(acc[0] + acc[1] + acc[2] + acc[3]);
      c.dcurv[v] = finite ? acc : std::array<double, 4>{0, 0, 0, 0};
    }
  });
}

}  // namespace

Curvature principal_curvatures(const Mesh& mesh, const Topology& topo, const std::vector<Vec3>& normals,
                               const CurvatureOptions& options) {
  detail::check_mesh_topology(mesh, topo, "geometry/curvature");
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles();
  if (static_cast<int>(normals.size()) != nv)
    throw InputError("geometry/curvature", "normals",
                     "expected " + std::to_string(nv) + " normals, found " + std::to_string(normals.size()));
  for (int v = 0; v < nv; ++v)
    if (!normals[v].allFinite() || std::fabs(normals[v].norm() - 1.0) > 1e-6)
      throw InputError("geometry/curvature", "normal " + std::to_string(v), "not a finite unit vector");

  if (options.areas && (options.areas->corner.size() != size_t(nt) || options.areas->vertex.size() != size_t(nv)))
    throw InputError("geometry/curvature", "options.areas", "do not match the mesh");
  const PointAreas own = options.areas ? PointAreas{} : point_areas(mesh, topo);
  const PointAreas& areas = options.areas ? *options.areas : own;
  // Frames are recomputed where needed rather than stored: fresh memory is the slow part here.
  std::vector<std::array<double, 3>> face_ii(nt);  // (L, M, N) in (t, b)
  std::vector<char> face_ok(nt, 0);

  // Per triangle: II from the normal variation along the edges (6 equations, 3 unknowns).
  tbb::parallel_for(tbb::blocked_range<int>(0, nt, 2048), [&](const tbb::blocked_range<int>& r) {
    for (int f = r.begin(); f < r.end(); ++f) {
      const Tri& tri = mesh.triangles[f];
      const FaceFrame fr = frame_of(mesh, f);
      if (!fr.valid) continue;
      double suu = 0, suv = 0, svv = 0;
      Eigen::Vector3d m = Eigen::Vector3d::Zero();
      for (int j = 0; j < 3; ++j) {
        const double u = fr.u[j], v = fr.v[j];
        suu += u * u, suv += u * v, svv += v * v;
        const Vec3 dn = normals[tri[(j + 2) % 3]] - normals[tri[(j + 1) % 3]];
        const double dnu = dn.dot(fr.t), dnv = dn.dot(fr.b);
        m[0] += dnu * u;
        m[1] += dnu * v + dnv * u;
        m[2] += dnv * v;
      }
      Eigen::Matrix3d w;
      w << suu, suv, 0, suv, suu + svv, suv, 0, suv, svv;
      Eigen::Vector3d x;
      if (!solve_spd<3>(w, m, x)) continue;
      face_ii[f] = {x[0], x[1], x[2]};
      face_ok[f] = 1;
    }
  });

  Curvature c;
  c.k1.assign(nv, 0.0);
  c.k2.assign(nv, 0.0);
  c.d1.resize(nv);
  c.d2.resize(nv);
  // Per vertex: initial frame, gather the face tensors, diagonalize.
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 1024), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      const Vec3& n = normals[v];
      Vec3 u = Vec3::Zero();
      const int first = topo.vertex_triangle_offset[v], last = topo.vertex_triangle_offset[v + 1];
      if (first < last) {  // trimesh2: an incident edge crossed with the normal
        const Tri& tri = mesh.triangles[topo.vertex_triangles[first]];
        const int j = detail::corner_of(tri, v);
        u = (mesh.positions[tri[(j + 1) % 3]] - mesh.positions[v]).cross(n);
      }
      const double un = u.norm();
      u = (un > 1e-300 && std::isfinite(un)) ? Vec3(u / un) : n.unitOrthogonal();
      const Vec3 w = n.cross(u);
      double ku = 0, kuv = 0, kv = 0, wsum = 0;
      for (int i = first; i < last; ++i) {
        const int f = topo.vertex_triangles[i];
        if (!face_ok[f]) continue;
        const double wt = areas.corner[f][detail::corner_of(mesh.triangles[f], v)];
        if (!(wt > 0)) continue;
        const FaceFrame fr = frame_of(mesh, f);
        double a, b, cc;
        project_curvature(fr.t, fr.b, face_ii[f][0], face_ii[f][1], face_ii[f][2], u, w, a, b, cc);
        ku += wt * a, kuv += wt * b, kv += wt * cc, wsum += wt;
      }
      if (wsum > 0) ku /= wsum, kuv /= wsum, kv /= wsum;
      if (!std::isfinite(ku) || !std::isfinite(kuv) || !std::isfinite(kv)) ku = kuv = kv = 0;
      diagonalize(u, w, ku, kuv, kv, n, c.d1[v], c.d2[v], c.k1[v], c.k2[v]);
    }
  });
  if (options.derivatives) derivatives(mesh, topo, areas, c);
  return c;
}

void curvature_derivatives(const Mesh& mesh, const Topology& topo, Curvature& c, const PointAreas* areas) {
  detail::check_mesh_topology(mesh, topo, "geometry/curvature");
  const size_t nv = mesh.positions.size();
  if (c.k1.size() != nv || c.k2.size() != nv || c.d1.size() != nv || c.d2.size() != nv)
    throw InputError("geometry/curvature", "curvature_derivatives", "curvature does not match the mesh");
  if (areas && (areas->corner.size() != size_t(mesh.num_triangles()) || areas->vertex.size() != nv))
    throw InputError("geometry/curvature", "areas", "do not match the mesh");
  if (areas) derivatives(mesh, topo, *areas, c);
  else derivatives(mesh, topo, point_areas(mesh, topo), c);
}

std::vector<double> mean_curvature(const Curvature& curvature) {
  if (curvature.k1.size() != curvature.k2.size())
    throw InputError("geometry/curvature", "mean_curvature", "k1 and k2 differ in size");
  std::vector<double> h(curvature.k1.size());
  for (size_t i = 0; i < h.size(); ++i) h[i] = 0.5 * (curvature.k1[i] + curvature.k2[i]);
  return h;
}

}  // namespace polychrome
