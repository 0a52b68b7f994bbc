// Smoothing by repeated area-weighted 1-ring averaging: k passes of
//   f'(v) = (A_v f(v) + Σ_{u ∈ N(v)} A_u f(u)) / (A_v + Σ_u A_u)
// approximate a Gaussian whose variance grows by s² per pass, s² the mesh's median per-axis
// variance of one such average (≈ 0.43 b² on a regular mesh). Tensors are moved between
// neighbouring frames only (one edge at a time), as trimesh2 diffuse_curv does over its whole
// neighbourhood. This is several times cheaper than trimesh2's per-vertex flood fill for the
// same σ (the work per pass is one 1-ring, with no distance tests). Gather per vertex (race-free).
#include "polychrome/geometry/diffusion.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include <tbb/parallel_for.h>

#include "checks.h"
#include "curvature_frames.h"
#include "polychrome/geometry/point_areas.h"

namespace polychrome {

namespace {

constexpr int kMaxPasses = 64;

void check_sigma(double sigma, const char* what) {
  if (!std::isfinite(sigma)) throw InputError("geometry/diffusion", what, "sigma is not finite");
}

void check_curvature(const Mesh& mesh, const Curvature& c, bool need_dcurv) {
  const size_t nv = mesh.positions.size();
  if (c.k1.size() != nv || c.k2.size() != nv || c.d1.size() != nv || c.d2.size() != nv ||
      (need_dcurv && c.dcurv.size() != nv))
    throw InputError("geometry/diffusion", "curvature", "does not match the mesh");
}

/// Vertex areas and the number of passes for σ.
struct Plan {
  std::vector<double> area;
  int passes = 0;
};

Plan plan(const Mesh& mesh, const Topology& topo, double sigma) {
  Plan p;
  p.area = point_areas(mesh, topo).vertex;
  const int nv = mesh.num_vertices();
  std::vector<double> var;
  var.reserve(nv);
  for (int v = 0; v < nv; ++v) {
    double w = p.area[v], m2 = 0;
    for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
      const int u = topo.ring_vertex[i];
      w += p.area[u];
      m2 += p.area[u] * (mesh.positions[u] - mesh.positions[v]).squaredNorm();
    }
    if (w > 0 && m2 > 0) var.push_back(0.5 * m2 / w);  // per tangent axis
  }
  if (var.empty()) return p;
  std::nth_element(var.begin(), var.begin() + var.size() / 2, var.end());
  const double s2 = var[var.size() / 2];
  p.passes = std::min(static_cast<int>(std::lround(sigma * sigma / s2)), kMaxPasses);  // 0: σ below the 1-ring scale
  return p;
}

/// One averaging pass: out[v] = finish(v, Σ A_u · gather(v, u), Σ A_u) over v and its ring.
template <class Acc, class Gather, class Finish>
void pass(const Topology& topo, const std::vector<double>& area, int nv, Gather&& gather, Finish&& finish) {
  tbb::parallel_for(tbb::blocked_range<int>(0, nv, 2048), [&](const tbb::blocked_range<int>& r) {
    for (int v = r.begin(); v < r.end(); ++v) {
      Acc acc;
      if constexpr (std::is_same_v<Acc, Vec3>)
        acc = Vec3::Zero();
      else
        acc.fill(0.0);
      double wsum = area[v];
      gather(v, v, area[v], acc);
      for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
        const int u = topo.ring_vertex[i];
        gather(v, u, area[u], acc);
        wsum += area[u];
      }
      finish(v, acc, wsum);
    }
  });
}

std::vector<Vec3> smooth_vectors(const Mesh& mesh, const Topology& topo, std::vector<Vec3> f, double sigma,
                                 bool normalize) {
  if (sigma <= 0) return f;
  const Plan p = plan(mesh, topo, sigma);
  std::vector<Vec3> next(f.size());
  for (int k = 0; k < p.passes; ++k) {
    pass<Vec3>(
        topo, p.area, mesh.num_vertices(), [&](int, int u, double w, Vec3& acc) { acc += w * f[u]; },
        [&](int v, const Vec3& acc, double wsum) {
          if (normalize) {
            const double n = acc.norm();
            next[v] = n > 0 && std::isfinite(n) ? Vec3(acc / n) : f[v];
          } else {
            next[v] = wsum > 0 && acc.allFinite() ? Vec3(acc / wsum) : f[v];
          }
        });
    f.swap(next);
  }
  return f;
}

}  // namespace

int smoothing_passes(const Mesh& mesh, const Topology& topo, double sigma) {
  detail::check_mesh_topology(mesh, topo, "geometry/diffusion");
  check_sigma(sigma, "smoothing_passes");
  return sigma > 0 ? plan(mesh, topo, sigma).passes : 0;
}

std::vector<Vec3> smooth_normals(const Mesh& mesh, const Topology& topo, const std::vector<Vec3>& normals,
                                 double sigma) {
  detail::check_mesh_topology(mesh, topo, "geometry/diffusion");
  check_sigma(sigma, "smooth_normals");
  if (normals.size() != mesh.positions.size())
    throw InputError("geometry/diffusion", "normals", "expected one per vertex");
  return smooth_vectors(mesh, topo, normals, sigma, true);
}

std::vector<Vec3> smooth_positions(const Mesh& mesh, const Topology& topo, double sigma) {
  detail::check_mesh_topology(mesh, topo, "geometry/diffusion");
  check_sigma(sigma, "smooth_positions");
  return smooth_vectors(mesh, topo, mesh.positions, sigma, false);
}

void smooth_curvature(const Mesh& mesh, const Topology& topo, Curvature& c, double sigma) {
  detail::check_mesh_topology(mesh, topo, "geometry/diffusion");
  check_sigma(sigma, "smooth_curvature");
  check_curvature(mesh, c, false);
  if (sigma <= 0) return;
  const Plan p = plan(mesh, topo, sigma);
  const int nv = mesh.num_vertices();
  std::vector<double> k1(nv), k2(nv);
  std::vector<Vec3> d1(nv), d2(nv);
  using Tensor = std::array<double, 3>;
  for (int k = 0; k < p.passes; ++k) {
    pass<Tensor>(
        topo, p.area, nv,
        [&](int v, int u, double w, Tensor& acc) {
          double a, b, cc;
          detail::project_curvature(c.d1[u], c.d2[u], c.k1[u], 0.0, c.k2[u], c.d1[v], c.d2[v], a, b, cc);
          acc[0] += w * a, acc[1] += w * b, acc[2] += w * cc;
        },
        [&](int v, const Tensor& acc, double wsum) {
          double ku = c.k1[v], kuv = 0, kv = c.k2[v];
          if (wsum > 0 && std::isfinite(acc[0] + acc[1] + acc[2]))
            ku = acc[0] / wsum, kuv = acc[1] / wsum, kv = acc[2] / wsum;
          detail::diagonalize(c.d1[v], c.d2[v], ku, kuv, kv, c.d1[v].cross(c.d2[v]), d1[v], d2[v], k1[v], k2[v]);
        });
    c.k1.swap(k1);
    c.k2.swap(k2);
    c.d1.swap(d1);
    c.d2.swap(d2);
  }
}

void smooth_curvature_derivatives(const Mesh& mesh, const Topology& topo, Curvature& c, double sigma) {
  detail::check_mesh_topology(mesh, topo, "geometry/diffusion");
  check_sigma(sigma, "smooth_curvature_derivatives");
  check_curvature(mesh, c, true);
  if (sigma <= 0) return;
  const Plan p = plan(mesh, topo, sigma);
  const int nv = mesh.num_vertices();
  using D4 = std::array<double, 4>;
  std::vector<D4> next(nv);
  for (int k = 0; k < p.passes; ++k) {
    pass<D4>(
        topo, p.area, nv,
        [&](int v, int u, double w, D4& acc) {
          const D4 d = u == v ? c.dcurv[u] : detail::project_dcurv(c.d1[u], c.d2[u], c.dcurv[u], c.d1[v], c.d2[v]);
          for (int i = 0; i < 4; ++i) acc[i] += w * d[i];
        },
        [&](int v, const D4& acc, double wsum) {
          D4 out = c.dcurv[v];
          if (wsum > 0 && std::isfinite(acc[0] + acc[1] + acc[2] + acc[3]))
            for (int i = 0; i < 4; ++i) out[i] = acc[i] / wsum;
          next[v] = out;
        });
    c.dcurv.swap(next);
  }
}

}  // namespace polychrome
