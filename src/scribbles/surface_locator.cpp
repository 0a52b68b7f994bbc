// polychrome — exact closest-point queries on a triangle mesh (SurfaceLocator).
//
// Why a hand-written AABB tree and no library:
// - nanoflann indexes points. A KD-tree over triangle centroids (or vertices) finds the nearest
//   centroid, not the nearest surface point: with long thin triangles the two differ, and making
//   it exact needs an expanding radius bounded by the longest edge, which degrades badly on
//   meshes with slivers (CAD models, scans with holes filled by long triangles).
// - CGAL's AABB_tree would be exact, but it is GPL-licensed (the project is MPL2-only for Eigen),
//   header-only with a Boost dependency, and costs many seconds of compile time per TU on a
//   shared 2-core machine.
// - A BVH with median splits, Ericson's closest-point routine and a best-first stack traversal
//   is ~150 lines, exact (pruning only uses lower bounds), and builds 400K triangles in
//   well under 0.1 s.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "polychrome/scribbles/surface_locator.h"
#include "../geometry/morton_code.h"

namespace polychrome {

namespace {

// Closest point on segment [a, b] to p; *t in [0, 1] (0 for a zero-length segment).
Vec3 closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, double* t) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  double s = 0.0;
  if (len2 > 0.0) s = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  *t = s;
  return a + s * ab;
}

// Degenerate (zero-area) triangle: the closest point lies on one of its three edges.
Vec3 closest_on_degenerate(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* bary) {
  double t;
  Vec3 best = closest_on_segment(p, a, b, &t);
  double best_d = (p - best).squaredNorm();
  *bary = Vec3(1 - t, t, 0);
  Vec3 q = closest_on_segment(p, b, c, &t);
  double d = (p - q).squaredNorm();
  if (d < best_d) best = q, best_d = d, *bary = Vec3(0, 1 - t, t);
  q = closest_on_segment(p, c, a, &t);
  d = (p - q).squaredNorm();
  if (d < best_d) best = q, best_d = d, *bary = Vec3(t, 0, 1 - t);
  return best;
}

}  // namespace

// Ericson, Real-Time Collision Detection (2005), Sec. 5.1.5 ClosestPtPointTriangle: classify p
// against the Voronoi regions of the vertices, edges and face of abc. Zero-area triangles (and
// the near-zero denominators they cause) fall back to the closest of the three edges.
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* bary) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    *bary = Vec3(1, 0, 0);
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    *bary = Vec3(0, 1, 0);
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
    const double v = d1 / (d1 - d3);
    *bary = Vec3(1 - v, v, 0);
    return a + v * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    *bary = Vec3(0, 0, 1);
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {
    const double w = d2 / (d2 - d6);
    *bary = Vec3(1 - w, 0, w);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0 && (d4 - d3) + (d5 - d6) > 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    *bary = Vec3(0, 1 - w, w);
    return b + w * (c - b);
  }
  // Face region. va + vb + vc = |ab × ac|²; for a (near) zero-area triangle the division is
  // meaningless, so use the edges instead.
  const double area2 = ab.cross(ac).squaredNorm();
  const double scale = ab.squaredNorm() * ac.squaredNorm();
  const double sum = va + vb + vc;
  if (!(area2 > 1e-24 * scale) || !(sum > 0)) return closest_on_degenerate(p, a, b, c, bary);
  const double denom = 1.0 / sum;
  const double v = vb * denom, w = vc * denom;
  *bary = Vec3(1 - v - w, v, w);
  return a + ab * v + ac * w;
}

namespace {

struct Box {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void add(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void add(const Box& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
};

// Rounds outward to float, so the float box contains the double one (pruning stays exact).
float float_down(double x) {
  if (!(x <= std::numeric_limits<float>::max())) return x > 0 ? std::numeric_limits<float>::max() : x;  // NaN stays
  if (x < -std::numeric_limits<float>::max()) return -std::numeric_limits<float>::infinity();
  const float f = static_cast<float>(x);
  return f > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float float_up(double x) { return -float_down(-x); }

// 32 bytes: float bounds rounded outward, children or triangles.
struct Node {
  float lo[3], hi[3];
  int first = 0;  ///< leaf: first index into order; inner: index of the left child
  int count = 0;  ///< leaf: number of triangles (> 0); inner: 0 (right child = left + 1)

  void set(const Box& b) {
    for (int k = 0; k < 3; ++k) lo[k] = float_down(b.lo[k]), hi[k] = float_up(b.hi[k]);
  }
  // Squared distance from p to the box (0 inside): a lower bound for every triangle in it.
  double squared_distance(const Vec3& p) const {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = std::max({double(lo[k]) - p[k], p[k] - double(hi[k]), 0.0});
      d2 += d * d;
    }
    return d2;
  }
};

constexpr int kLeafSize = 4;
constexpr int kMaxDepth = 96;  // the build gives depth <= 63 + log2(#T) + 1 < 96

}  // namespace

struct SurfaceLocator::Impl {
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  std::vector<int> order;   ///< triangle ids in leaf order
  std::vector<Tri> leaf_tris;  ///< triangles[order[i]]
  std::vector<Node> nodes;  ///< nodes[0] is the root; children are stored next to each other
  std::vector<int> face_tri_offset;  ///< #F+1 CSR: the triangles of each input face
  std::vector<int> face_tris;

  void build();
};

// Linear BVH (Lauterbach et al. 2009): sort the triangles by the Morton code of their centroid,
// split each range where the highest differing code bit changes (in the middle when all codes
// are equal), then compute the boxes bottom-up. One sort and linear passes: ~0.1 s for 400K
// triangles. Depth <= 63 bit splits + log2(#T) middle splits.
void SurfaceLocator::Impl::build() {
  const std::size_t count = triangles.size();
  const int nt = static_cast<int>(count);
  order.resize(count);
  if (count == 0) return;
  std::vector<Vec3> centroid(count);
  Box cbox;
  for (int t = 0; t < nt; ++t) {
    const Tri& tri = triangles[t];
    centroid[t] = (positions[tri[0]] + positions[tri[1]] + positions[tri[2]]) / 3.0;
    cbox.add(centroid[t]);
  }
  const Vec3 ext = cbox.hi - cbox.lo;
  Vec3 scale;
  for (int k = 0; k < 3; ++k) scale[k] = ext[k] > 0 && std::isfinite(ext[k]) ? 2097151.0 / ext[k] : 0.0;
  std::vector<std::pair<std::uint64_t, int>> keys(count);
  for (int t = 0; t < nt; ++t) {
    std::uint64_t code = 0;
    for (int k = 0; k < 3; ++k) {
      double q = (centroid[t][k] - cbox.lo[k]) * scale[k];
      q = std::isfinite(q) ? std::clamp(q, 0.0, 2097151.0) : 0.0;  // NaN positions: any cell
      code |= detail::spread_bits(static_cast<std::uint64_t>(q)) << k;
    }
    keys[t] = {code, t};
  }
  std::sort(keys.begin(), keys.end());
  std::vector<std::uint64_t> code(count);
  for (int i = 0; i < nt; ++i) {
    code[i] = keys[i].first;
    order[i] = keys[i].second;
  }
  keys = {};

  nodes.reserve(2 * count);  // leaves hold 1..kLeafSize triangles: < 2 #T nodes
  nodes.push_back(Node{});
  struct Range {
    int node, begin, end;
  };
  std::vector<Range> todo{{0, 0, nt}};
  while (!todo.empty()) {
    const Range r = todo.back();
    todo.pop_back();
    const int n = r.end - r.begin;
    if (n <= kLeafSize) {
      nodes[r.node].first = r.begin;
      nodes[r.node].count = n;
      continue;
    }
    const std::uint64_t a = code[r.begin], b = code[r.end - 1];
    int mid = r.begin + n / 2;
    if (a != b) {
      const int bit = 63 - __builtin_clzll(a ^ b);
      mid = static_cast<int>(std::partition_point(code.begin() + r.begin, code.begin() + r.end,
                                                  [&](std::uint64_t c) { return ((c >> bit) & 1) == 0; }) -
                             code.begin());
    }
    const int left = static_cast<int>(nodes.size());
    nodes.push_back(Node{});
    nodes.push_back(Node{});
    nodes[r.node].first = left;
    nodes[r.node].count = 0;
    todo.push_back({left, r.begin, mid});
    todo.push_back({left + 1, mid, r.end});
  }
  // Triangles in leaf order (one indirection less per query), then boxes bottom-up: children
  // always come after their parent.
  leaf_tris.resize(count);
  for (int i = 0; i < nt; ++i) leaf_tris[i] = triangles[order[i]];
  for (int i = static_cast<int>(nodes.size()) - 1; i >= 0; --i) {
    Node& node = nodes[i];
    if (node.count > 0) {
      Box box;
      for (int j = node.first; j < node.first + node.count; ++j)
        for (int k = 0; k < 3; ++k) box.add(positions[leaf_tris[j][k]]);
      node.set(box);
    } else {
      const Node &l = nodes[node.first], &r = nodes[node.first + 1];
      for (int k = 0; k < 3; ++k) node.lo[k] = std::min(l.lo[k], r.lo[k]), node.hi[k] = std::max(l.hi[k], r.hi[k]);
    }
  }
}

SurfaceLocator::SurfaceLocator(const Mesh& mesh) : impl_(new Impl) {
  try {
    impl_->positions = mesh.positions;
    impl_->triangles = mesh.triangles;
    const int nv = mesh.num_vertices();
    for (const Tri& t : impl_->triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] < 0 || t[k] >= nv)
          throw std::invalid_argument("SurfaceLocator: triangle vertex id " + std::to_string(t[k]) +
                                      " out of range (" + std::to_string(nv) + " vertices)");
    // Input face → its triangles (counting sort over Mesh::triangle_face, in triangle order).
    const int nf = mesh.num_faces();
    impl_->face_tri_offset.assign(nf + 1, 0);
    const int nt = mesh.num_triangles();
    const bool have_map = static_cast<int>(mesh.triangle_face.size()) == nt;
    if (have_map) {
      for (int t = 0; t < nt; ++t) {
        const int f = mesh.triangle_face[t];
        if (f >= 0 && f < nf) ++impl_->face_tri_offset[f + 1];
      }
      for (int f = 0; f < nf; ++f) impl_->face_tri_offset[f + 1] += impl_->face_tri_offset[f];
      impl_->face_tris.resize(impl_->face_tri_offset[nf]);
      std::vector<int> fill(impl_->face_tri_offset.begin(), impl_->face_tri_offset.end() - 1);
      for (int t = 0; t < nt; ++t) {
        const int f = mesh.triangle_face[t];
        if (f >= 0 && f < nf) impl_->face_tris[fill[f]++] = t;
      }
    }
    impl_->build();
    impl_->triangles = {};  // only the build reads them (the leaves keep their own copy)
  } catch (...) {
    delete impl_;
    throw;
  }
}

SurfaceLocator::~SurfaceLocator() { delete impl_; }

SurfaceLocator::Hit SurfaceLocator::closest(const Vec3& p) const {
  Hit hit;
  const Impl& m = *impl_;
  if (m.nodes.empty() || !p.allFinite()) return hit;
  double best = std::numeric_limits<double>::infinity();
  // Best-first depth-first traversal with an explicit stack: nearer child first, prune boxes
  // whose lower bound is not below the best distance so far (exact: no approximation).
  struct Entry {
    int node;
    double d2;
  };
  Entry stack[2 * kMaxDepth + 2];
  int top = 0;
  stack[top++] = {0, m.nodes[0].squared_distance(p)};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.d2 >= best) continue;
    const Node& node = m.nodes[e.node];
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const Tri& tri = m.leaf_tris[i];
        Vec3 bary;
        const Vec3 q = closest_point_on_triangle(p, m.positions[tri[0]], m.positions[tri[1]],
                                                         m.positions[tri[2]], &bary);
        const double d2 = (p - q).squaredNorm();
        if (d2 < best) {
          best = d2;
          hit.triangle = m.order[i];
          hit.bary = bary;
          hit.point = q;
        }
      }
      continue;
    }
    const int l = node.first, r = node.first + 1;
    const double dl = m.nodes[l].squared_distance(p), dr = m.nodes[r].squared_distance(p);
    // Push the farther child first so the nearer one is popped next. `<=` keeps ties.
    if (dl <= dr) {
      if (dr <= best) stack[top++] = {r, dr};
      if (dl <= best) stack[top++] = {l, dl};
    } else {
      if (dl <= best) stack[top++] = {l, dl};
      if (dr <= best) stack[top++] = {r, dr};
    }
  }
  hit.distance = std::sqrt(best);
  return hit;
}

int SurfaceLocator::closest_triangle(const Vec3& p, Vec3* bary) const {
  const Hit h = closest(p);
  if (bary) *bary = h.bary;
  return h.triangle;
}

int SurfaceLocator::num_face_triangles(int face) const {
  const auto& off = impl_->face_tri_offset;
  if (face < 0 || face + 1 >= static_cast<int>(off.size())) return 0;
  return off[face + 1] - off[face];
}

int SurfaceLocator::face_triangle(int face, int k) const {
  if (k < 0 || k >= num_face_triangles(face)) return -1;
  return impl_->face_tris[impl_->face_tri_offset[face] + k];
}

}  // namespace polychrome
