// polychrome — crisp_borders: cut each triangle along the borders of the propagated labels.
// See the header for the scheme and its guarantees. Why per edge first: the cut points are the
// only vertices two triangles share, so computing them once per edge (with the edge oriented
// from its lower to its higher vertex id) makes both sides agree bit for bit.
#include "polychrome/regions/crisp_borders.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "polychrome/topology.h"

namespace polychrome {
namespace {

/// Label runs along an edge, parameterized from its lower vertex (t = 0) to its higher (t = 1):
/// run r covers [cut r-1, cut r]; cuts.size() == labels.size() - 1.
struct EdgeRuns {
  std::vector<int> labels;
  std::vector<double> cuts;
};

/// Upper envelope of the K lines f_k(t) = a_k + t (b_k − a_k) over [0, 1].
EdgeRuns envelope(const double* a, const double* b, int K) {
  EdgeRuns r;
  const auto slope = [&](int k) { return b[k] - a[k]; };
  int L = 0;
  for (int k = 1; k < K; ++k)
    if (a[k] > a[L] || (a[k] == a[L] && slope(k) > slope(L))) L = k;
  r.labels.push_back(L);
  double t = 0;
  for (int guard = 0; guard <= K; ++guard) {  // the leading slope strictly grows: at most K switches
    int next = -1;
    double best = 1.0;
    for (int j = 0; j < K; ++j) {
      if (j == L || !(slope(j) > slope(L))) continue;
      double tj = (a[L] - a[j]) / (slope(j) - slope(L));  // f_j(tj) = f_L(tj)
      tj = std::max(tj, t);
      if (tj < best || (tj == best && next >= 0 && slope(j) > slope(next))) best = tj, next = j;
    }
    if (next < 0 || best >= 1.0) break;
    r.cuts.push_back(best);
    r.labels.push_back(next);
    t = best;
    L = next;
  }
  return r;
}

/// Drops runs shorter than `snap` (and empty ones): a cut near an end moves onto the vertex, two
/// close cuts merge at their midpoint (and vanish when the runs either side share a label).
void snap_runs(EdgeRuns& r, double snap) {
  const double min_len = std::max(snap, 1e-12);
  while (r.labels.size() > 1) {
    const size_t n = r.labels.size();
    size_t shortest = 0;
    double len_min = 2.0;
    for (size_t i = 0; i < n; ++i) {
      const double lo = i == 0 ? 0.0 : r.cuts[i - 1], hi = i + 1 == n ? 1.0 : r.cuts[i];
      if (hi - lo < len_min) len_min = hi - lo, shortest = i;
    }
    if (len_min >= min_len) break;
    const size_t i = shortest;
    if (i == 0) {
      r.labels.erase(r.labels.begin());
      r.cuts.erase(r.cuts.begin());
    } else if (i + 1 == n) {
      r.labels.pop_back();
      r.cuts.pop_back();
    } else {
      const double mid = 0.5 * (r.cuts[i - 1] + r.cuts[i]);
      r.labels.erase(r.labels.begin() + static_cast<long>(i));
      r.cuts.erase(r.cuts.begin() + static_cast<long>(i));
      r.cuts[i - 1] = mid;
      if (r.labels[i - 1] == r.labels[i]) {
        r.labels.erase(r.labels.begin() + static_cast<long>(i));
        r.cuts.erase(r.cuts.begin() + static_cast<long>(i - 1));
      }
    }
  }
}

struct Builder {
  const Mesh& mesh;
  int K;
  std::vector<Vec3> positions;
  std::vector<double> prob;  // #V' × K

  int add_vertex(const std::array<double, 3>& bary, const Tri& corners) {
    Vec3 p = Vec3::Zero();
    for (int i = 0; i < 3; ++i) p += bary[i] * mesh.positions[corners[i]];
    positions.push_back(p);
    const size_t base = prob.size();
    prob.resize(base + K, 0.0);
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < K; ++k) prob[base + k] += bary[i] * prob[static_cast<size_t>(corners[i]) * K + k];
    return static_cast<int>(positions.size()) - 1;
  }
};

struct BoundaryPoint {
  int vertex;
  std::array<double, 3> bary;
  bool corner;
};

struct OutTri {
  int label, source;
  Tri v;
};

double tri_area(const Vec3& a, const Vec3& b, const Vec3& c) { return 0.5 * (b - a).cross(c - a).norm(); }

}  // namespace

CrispMesh crisp_borders(const Mesh& mesh, const LabelProbabilities& p, const CrispOptions& options) {
  const int nv = mesh.num_vertices(), K = p.num_labels;
  if (K < 0 || p.p.size() != static_cast<size_t>(nv) * static_cast<size_t>(K) || p.colored.size() != static_cast<size_t>(nv))
    throw InputError("crisp borders", "probabilities",
                     std::to_string(p.p.size()) + " values for " + std::to_string(nv) + " vertices × " +
                         std::to_string(K) + " labels");
  if (!(options.snap_fraction >= 0.0 && options.snap_fraction < 0.25))
    throw InputError("crisp borders", "snap_fraction", "must lie in [0, 0.25)");
  for (double v : p.p)
    if (!std::isfinite(v)) throw InputError("crisp borders", "probabilities", "non-finite value");

  const Topology topo = build_topology(mesh);
  Builder b{mesh, K, mesh.positions, p.p};

  // 1. Edges: runs and their cut vertices, once per edge.
  const int ne = topo.num_edges();
  std::vector<int> single(ne, -1);  // the label of an edge with one run, else -2
  std::vector<EdgeRuns> runs_store;
  std::vector<std::vector<int>> cut_vertices_store;
  std::vector<int> edge_store(ne, -1);
  const auto vertex_label = [&](int v) {
    if (!p.colored[v] || K == 0) return -1;
    const double* row = &p.p[static_cast<size_t>(v) * K];
    return static_cast<int>(std::max_element(row, row + K) - row);
  };
  for (int e = 0; e < ne; ++e) {
    const int i = topo.edges[e][0], j = topo.edges[e][1];
    const int li = vertex_label(i), lj = vertex_label(j);
    if (li < 0 || lj < 0 || li == lj) {
      single[e] = (li < 0 || lj < 0) ? -1 : li;
      continue;
    }
    EdgeRuns r = envelope(&p.p[static_cast<size_t>(i) * K], &p.p[static_cast<size_t>(j) * K], K);
    snap_runs(r, options.snap_fraction);
    if (r.labels.size() == 1) {
      single[e] = r.labels[0];
      continue;
    }
    single[e] = -2;
    std::vector<int> cv;
    const Tri corners{i, j, j};
    for (double t : r.cuts) cv.push_back(b.add_vertex({1.0 - t, t, 0.0}, corners));
    edge_store[e] = static_cast<int>(runs_store.size());
    runs_store.push_back(std::move(r));
    cut_vertices_store.push_back(std::move(cv));
  }

  // 2. Triangles.
  std::vector<OutTri> out;
  out.reserve(mesh.triangles.size() + mesh.triangles.size() / 4);
  int cut_triangles = 0;
  std::vector<BoundaryPoint> pts;
  std::vector<int> seg;
  // The junction vertex keeps every barycentric coordinate ≥ min_bary (1/6 at the default snap).
  const double min_bary = std::min(1.0 / 6.0, options.snap_fraction * 5.0 / 3.0);
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const Tri& c = mesh.triangles[t];
    pts.clear();
    seg.clear();
    for (int s = 0; s < 3; ++s) {
      const int from = c[s], to = c[(s + 1) % 3];
      const int e = topo.triangle_edges[t][(s + 2) % 3];  // opposite corner s+2: edge (c[s], c[s+1])
      std::array<double, 3> bc{0, 0, 0};
      bc[s] = 1;
      pts.push_back({from, bc, true});
      if (single[e] != -2) {
        seg.push_back(single[e]);
        continue;
      }
      const EdgeRuns& r = runs_store[edge_store[e]];
      const std::vector<int>& cv = cut_vertices_store[edge_store[e]];
      const bool forward = from < to;
      const int n = static_cast<int>(r.labels.size());
      for (int q = 0; q < n; ++q) {
        const int run = forward ? q : n - 1 - q;
        seg.push_back(r.labels[run]);
        if (q + 1 < n) {
          const int cut = forward ? q : n - 2 - q;
          const double tt = forward ? r.cuts[cut] : 1.0 - r.cuts[cut];  // parameter from `from`
          std::array<double, 3> bp{0, 0, 0};
          bp[s] = 1.0 - tt;
          bp[(s + 1) % 3] = tt;
          pts.push_back({cv[cut], bp, false});
        }
      }
    }
    const int np = static_cast<int>(pts.size());
    // A label that holds one whole side and nothing else (its cut points snapped onto the
    // corners) has no area here: the side becomes a border and the labels either side take it.
    for (bool changed = true; changed;) {
      changed = false;
      for (int i = 0; i < np; ++i) {
        const int next = (i + 1) % np, before = (i + np - 1) % np;
        if (pts[i].corner && pts[next].corner && seg[before] == seg[next] && seg[i] != seg[next]) {
          seg[i] = seg[next];
          changed = true;
        }
      }
    }
    bool uniform = true;
    for (int i = 1; i < np; ++i) uniform = uniform && seg[i] == seg[0];
    if (uniform) {
      out.push_back({seg[0], t, c});
      continue;
    }
    ++cut_triangles;
    // Runs: maximal cyclic stretches of equal segment labels, starting at a transition point.
    int start = 0;
    while (seg[(start + np - 1) % np] == seg[start]) ++start;
    struct Run {
      int first, last, label;  // boundary point indices (cyclic, first..last), label
      int interior_corners;
    };
    std::vector<Run> runs;
    for (int q = 0; q < np;) {
      const int i0 = (start + q) % np;
      int len = 1;
      while (q + len < np && seg[(start + q + len) % np] == seg[i0]) ++len;
      Run r{i0, (i0 + len) % np, seg[i0], 0};
      for (int k = 1; k < len; ++k) r.interior_corners += pts[(i0 + k) % np].corner ? 1 : 0;
      runs.push_back(r);
      q += len;
    }
    if (runs.size() == 2 && runs[0].interior_corners > 0 && runs[1].interior_corners > 0) {
      // One straight cut between the two transition points: two convex polygons.
      for (const Run& r : runs) {
        std::vector<int> poly;
        for (int i = r.first;; i = (i + 1) % np) {
          poly.push_back(i);
          if (i == r.last) break;
        }
        // Fan from the point that maximizes the smallest triangle (a triangle or a quadrilateral).
        const int m = static_cast<int>(poly.size());
        int best_root = 0;
        double best_min = -1;
        for (int root = 0; root < m; ++root) {
          double mn = 1e300;
          for (int k = 1; k + 1 < m; ++k)
            mn = std::min(mn, tri_area(b.positions[pts[poly[root]].vertex], b.positions[pts[poly[(root + k) % m]].vertex],
                                       b.positions[pts[poly[(root + k + 1) % m]].vertex]));
          if (mn > best_min) best_min = mn, best_root = root;
        }
        for (int k = 1; k + 1 < m; ++k)
          out.push_back({r.label, t,
                         Tri{pts[poly[best_root]].vertex, pts[poly[(best_root + k) % m]].vertex,
                             pts[poly[(best_root + k + 1) % m]].vertex}});
      }
      continue;
    }
    // Where the borders meet: P_a = P_b = P_c for three labels, else the cut points' mean.
    std::vector<int> labels;
    for (const Run& r : runs)
      if (std::find(labels.begin(), labels.end(), r.label) == labels.end()) labels.push_back(r.label);
    std::array<double, 3> center{0, 0, 0};
    bool have_center = false;
    if (labels.size() == 3 && K > 0) {
      const auto P = [&](int corner, int k) { return p.p[static_cast<size_t>(c[corner]) * K + k]; };
      double d1[3], d2[3];
      for (int i = 0; i < 3; ++i) d1[i] = P(i, labels[0]) - P(i, labels[1]), d2[i] = P(i, labels[0]) - P(i, labels[2]);
      // d(x, y) = d[2] + x (d[0] − d[2]) + y (d[1] − d[2]) = 0 for both.
      const double a11 = d1[0] - d1[2], a12 = d1[1] - d1[2], a21 = d2[0] - d2[2], a22 = d2[1] - d2[2];
      const double det = a11 * a22 - a12 * a21;
      const double scale = std::abs(a11 * a22) + std::abs(a12 * a21);
      if (std::abs(det) > 1e-12 * scale && scale > 0) {
        const double x = (-d1[2] * a22 + d2[2] * a12) / det, y = (-a11 * d2[2] + a21 * d1[2]) / det;
        center = {x, y, 1.0 - x - y};
        have_center = std::isfinite(x) && std::isfinite(y);
      }
    }
    if (!have_center) {
      center = {0, 0, 0};
      for (const Run& r : runs)
        for (int i = 0; i < 3; ++i) center[i] += pts[r.first].bary[i] / static_cast<double>(runs.size());
    }
    const double lo = std::min({center[0], center[1], center[2]});
    if (lo < min_bary) {  // blend towards the centroid until every coordinate is ≥ min_bary
      const double lambda = (min_bary - lo) / (1.0 / 3.0 - lo);
      for (double& x : center) x = (1.0 - lambda) * x + lambda / 3.0;
    }
    const int cv = b.add_vertex(center, c);
    for (int i = 0; i < np; ++i) out.push_back({seg[i], t, Tri{pts[i].vertex, pts[(i + 1) % np].vertex, cv}});
  }

  std::stable_sort(out.begin(), out.end(), [](const OutTri& x, const OutTri& y) {
    const unsigned ux = static_cast<unsigned>(x.label), uy = static_cast<unsigned>(y.label);  // -1 sorts last
    return ux < uy;
  });
  CrispMesh r;
  r.num_input_vertices = nv;
  r.num_labels = K;
  r.cut_triangles = cut_triangles;
  std::vector<Tri> tris;
  tris.reserve(out.size());
  r.triangle_labels.reserve(out.size());
  r.source_triangle.reserve(out.size());
  for (const OutTri& o : out) {
    tris.push_back(o.v);
    r.triangle_labels.push_back(o.label);
    r.source_triangle.push_back(o.source);
  }
  r.mesh = Mesh::from_triangles(std::move(b.positions), std::move(tris));
  r.vertex_probabilities = std::move(b.prob);
  return r;
}

std::vector<Vec3> crisp_vertex_colors(const CrispMesh& crisp, const std::vector<Vec3>& label_rgb,
                                      const std::vector<Vec3>& input_vertex_colors) {
  const int nv = crisp.mesh.num_vertices(), K = crisp.num_labels;
  if (static_cast<int>(label_rgb.size()) != K) throw InputError("crisp borders", "colors", "one color per label expected");
  if (static_cast<int>(input_vertex_colors.size()) != crisp.num_input_vertices)
    throw InputError("crisp borders", "colors", "one color per input vertex expected");
  std::vector<Vec3> out(input_vertex_colors);
  out.resize(nv, Vec3::Zero());
  for (int v = crisp.num_input_vertices; v < nv; ++v) {
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < K; ++k) c += crisp.vertex_probabilities[static_cast<size_t>(v) * K + k] * label_rgb[k];
    out[v] = c;
  }
  return out;
}

double region_border_length(const Mesh& mesh, const std::vector<int>& triangle_labels) {
  if (triangle_labels.size() != mesh.triangles.size())
    throw InputError("border length", "labels", "one label per triangle expected");
  const Topology topo = build_topology(mesh);
  double total = 0;
  for (int e = 0; e < topo.num_edges(); ++e) {
    const int b0 = topo.edge_triangle_offset[e], b1 = topo.edge_triangle_offset[e + 1];
    bool differ = false;
    for (int k = b0 + 1; k < b1; ++k) differ = differ || triangle_labels[topo.edge_triangles[k]] != triangle_labels[topo.edge_triangles[b0]];
    if (differ) total += (mesh.positions[topo.edges[e][0]] - mesh.positions[topo.edges[e][1]]).norm();
  }
  return total;
}

}  // namespace polychrome
