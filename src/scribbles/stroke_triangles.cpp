// polychrome — stroke rasterization: the triangles a polyline of scribble points crosses.
//
// A stroke is a polyline of scribble points. Each point is located on a triangle; between two
// consecutive points the stroke is walked along the surface: the 3D segment between the two
// surface points is sampled at steps of 1/4 of the local mean edge length and each sample is
// snapped to the closest surface point. Two consecutive triangles that share no vertex (the
// segment cut through a thin part, or left the surface of a curved region) are bridged by the
// shortest centroid path over triangles sharing a vertex (A*, bounded), so the result is a
// chain in which consecutive triangles touch wherever the surface is connected.
//

#include <algorithm>
#include <cmath>
#include <queue>

#include "polychrome/scribbles/stroke_triangles.h"

namespace polychrome {

namespace {

constexpr double kStepFraction = 0.25;     ///< sample step / local mean edge length
constexpr int kMaxSamplesPerSegment = 10000;  ///< step >= |segment| / this, whatever the edges
constexpr int kMaxBridgeExpansions = 20000;   ///< A* gives up (leaves the gap) after this many

// A scribble point on the surface.
struct Located {
  int tri = -1;
  Vec3 point = Vec3::Zero();
};

double mean_edge(const Mesh& m, int t) {
  const Tri& tri = m.triangles[t];
  const Vec3 &p0 = m.positions[tri[0]], &p1 = m.positions[tri[1]], &p2 = m.positions[tri[2]];
  return ((p0 - p1).norm() + (p1 - p2).norm() + (p2 - p0).norm()) / 3.0;
}

Vec3 centroid(const Mesh& m, int t) {
  const Tri& tri = m.triangles[t];
  return (m.positions[tri[0]] + m.positions[tri[1]] + m.positions[tri[2]]) / 3.0;
}

bool share_vertex(const Mesh& m, int s, int t) {
  const Tri &a = m.triangles[s], &b = m.triangles[t];
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (a[i] == b[j]) return true;
  return false;
}

// Locates one scribble point; false when it cannot be (ids out of range, an isolated vertex, a
// face without triangles and no surface at all).
bool locate(const Mesh& mesh, const Topology& topo, const SurfaceLocator& loc, const ScribblePoint& sp,
            Located* out) {
  const int nv = mesh.num_vertices();
  switch (sp.kind) {
    case ScribblePoint::Kind::Face: {
      const int f = sp.face;
      if (f < 0 || f >= mesh.num_faces() || mesh.face_size(f) < 3) return false;
      const int* fv = &mesh.face_vertices[mesh.face_offsets[f]];
      for (int k = 0; k < 3; ++k)
        if (fv[k] < 0 || fv[k] >= nv) return false;
      // Clamp the tolerated tiny negatives and renormalize.
      double b[3], sum = 0;
      for (int k = 0; k < 3; ++k) sum += b[k] = std::isfinite(sp.bary[k]) ? std::max(sp.bary[k], 0.0) : 0.0;
      for (int k = 0; k < 3; ++k) b[k] = sum > 0 ? b[k] / sum : 1.0 / 3.0;
      const Vec3 p = b[0] * mesh.positions[fv[0]] + b[1] * mesh.positions[fv[1]] + b[2] * mesh.positions[fv[2]];
      out->point = p;
      const int n = loc.num_face_triangles(f);
      if (n == 0) {  // the reader dropped this face's triangles: snap to the surface instead
        const auto hit = loc.closest(p);
        if (hit.triangle < 0) return false;
        out->tri = hit.triangle;
        out->point = hit.point;
        return true;
      }
      const int t0 = loc.face_triangle(f, 0);
      const Tri& tri0 = mesh.triangles[t0];
      if (tri0[0] == fv[0] && tri0[1] == fv[1] && tri0[2] == fv[2]) {  // the usual fan: bary is exact
        out->tri = t0;
        return true;
      }
      // Otherwise the face's triangle closest to p (p lies on it for a planar polygon).
      double best = std::numeric_limits<double>::infinity();
      for (int k = 0; k < n; ++k) {
        const int t = loc.face_triangle(f, k);
        const Tri& tr = mesh.triangles[t];
        Vec3 bary;
        const Vec3 q = closest_point_on_triangle(p, mesh.positions[tr[0]], mesh.positions[tr[1]],
                                                 mesh.positions[tr[2]], &bary);
        const double d = (q - p).squaredNorm();
        if (d < best) best = d, out->tri = t, out->point = q;
      }
      return out->tri >= 0;
    }
    case ScribblePoint::Kind::Vertex: {
      const int v = sp.vertex;
      if (v < 0 || v >= nv || v + 1 >= static_cast<int>(topo.vertex_triangle_offset.size())) return false;
      if (topo.vertex_triangle_offset[v] == topo.vertex_triangle_offset[v + 1]) return false;  // isolated
      out->tri = topo.vertex_triangles[topo.vertex_triangle_offset[v]];
      out->point = mesh.positions[v];
      return true;
    }
    case ScribblePoint::Kind::Position: {
      const auto hit = loc.closest(sp.position);
      if (hit.triangle < 0) return false;
      out->tri = hit.triangle;
      out->point = hit.point;
      return true;
    }
  }
  return false;
}

// A* over triangles sharing a vertex, edge cost = distance between centroids, heuristic = the
// straight distance to the target's centroid (consistent). Dense per-triangle state is allocated
// once per walk and reset by a stamp.
class Bridger {
 public:
  Bridger(const Mesh& mesh, const Topology& topo) : mesh_(mesh), topo_(topo) {}

  // The triangles strictly between `from` and `to`, in order; false when none was found within
  // the expansion budget (different components, or very far apart).
  bool path(int from, int to, std::vector<int>* between) {
    const int nt = mesh_.num_triangles();
    if (static_cast<int>(stamp_.size()) != nt) {
      stamp_.assign(nt, 0);
      g_.assign(nt, 0.0);
      parent_.assign(nt, -1);
      closed_.assign(nt, 0);
    }
    if (++current_ == 0) {  // stamp wrapped around: reset
      std::fill(stamp_.begin(), stamp_.end(), 0);
      current_ = 1;
    }
    const Vec3 goal = centroid(mesh_, to);
    using Item = std::pair<double, int>;  // (f = g + h, triangle)
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    auto touch = [&](int t, double g, int parent) {
      if (stamp_[t] != current_) {
        stamp_[t] = current_;
        closed_[t] = 0;
      } else if (closed_[t] || g >= g_[t]) {
        return;
      }
      g_[t] = g;
      parent_[t] = parent;
      open.push({g + (centroid(mesh_, t) - goal).norm(), t});
    };
    touch(from, 0.0, -1);
    int expansions = 0;
    while (!open.empty()) {
      const auto [f, t] = open.top();
      open.pop();
      if (closed_[t]) continue;
      closed_[t] = 1;
      if (t == to) {
        between->clear();
        for (int u = parent_[to]; u != from && u >= 0; u = parent_[u]) between->push_back(u);
        std::reverse(between->begin(), between->end());
        return true;
      }
      if (++expansions > kMaxBridgeExpansions) return false;
      const Vec3 ct = centroid(mesh_, t);
      for (int k = 0; k < 3; ++k) {
        const int v = mesh_.triangles[t][k];
        for (int i = topo_.vertex_triangle_offset[v]; i < topo_.vertex_triangle_offset[v + 1]; ++i) {
          const int u = topo_.vertex_triangles[i];
          if (u != t) touch(u, g_[t] + (centroid(mesh_, u) - ct).norm(), t);
        }
      }
    }
    return false;
  }

 private:
  const Mesh& mesh_;
  const Topology& topo_;
  std::vector<unsigned> stamp_;
  std::vector<double> g_;
  std::vector<int> parent_;
  std::vector<char> closed_;
  unsigned current_ = 0;
};

}  // namespace

std::vector<StrokeStep> stroke_walk(const Mesh& mesh, const Topology& topo, const SurfaceLocator& loc,
                                    const std::vector<ScribblePoint>& points) {
  std::vector<StrokeStep> steps;
  if (mesh.num_triangles() == 0) return steps;
  Bridger bridger(mesh, topo);
  std::vector<int> between;
  auto add = [&](int tri, const Vec3& p) {
    if (!steps.empty() && steps.back().tri != tri && !share_vertex(mesh, steps.back().tri, tri)) {
      const Vec3 prev = steps.back().a;
      if (bridger.path(steps.back().tri, tri, &between))
        for (int u : between) steps.push_back({u, prev, p});
    }
    steps.push_back({tri, p, p});
  };
  bool have_prev = false;
  Located prev;
  for (const ScribblePoint& sp : points) {
    Located cur;
    if (!locate(mesh, topo, loc, sp, &cur)) continue;  // e.g. an isolated vertex: ignored
    if (have_prev) {
      // Sample the open segment (prev.point, cur.point) and snap the samples to the surface.
      const Vec3 d = cur.point - prev.point;
      const double len = d.norm();
      if (len > 0) {
        const double min_step = len / kMaxSamplesPerSegment;
        double t = 0;
        int tri = prev.tri;
        for (;;) {
          t += std::max(kStepFraction * mean_edge(mesh, tri), min_step) / len;
          if (!(t < 1.0)) break;
          const auto hit = loc.closest(prev.point + t * d);
          if (hit.triangle < 0) break;
          add(hit.triangle, hit.point);
          tri = hit.triangle;
        }
      }
    }
    add(cur.tri, cur.point);
    prev = cur;
    have_prev = true;
  }
  return steps;
}

std::vector<int> stroke_triangles(const Mesh& mesh, const Topology& topo, const SurfaceLocator& locator,
                                  const std::vector<ScribblePoint>& points) {
  std::vector<int> out;
  for (const StrokeStep& s : stroke_walk(mesh, topo, locator, points))
    if (out.empty() || out.back() != s.tri) out.push_back(s.tri);
  return out;
}

}  // namespace polychrome
