// Every vertex stays joined to the strokes of its component, whatever the penalties do (issue:
// "every valid mesh colorizes"). The cases are those that cut regions off before: a region
// enclosed by a closed valley with no stroke inside, a valley across a thin neck, two valleys
// one vertex apart; each through propagation_weights() (similarity 0 on the valley edges, as
// Eq. 8 gives for a penalty of 1, and a strong geometric factor on one side, which made the old
// absolute floor of 1e-12 vanish in floating point beside the other weights), then solved
// from scratch and through every incremental path; and PSB mesh 351, which failed with "not
// positive definite".
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/field/feature_line_field.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/propagation/weights.h"
#include "polychrome/scribbles.h"
#include "test_support.h"

using namespace polychrome;

namespace {

/// A flat n × n grid over the unit square, with a similarity and a geometric factor per edge.
struct Plate {
  int n = 0;
  Mesh mesh;
  Topology topo;
  std::vector<double> similarity, geometric;
  int vertex(int i, int j) const { return j * (n + 1) + i; }
  Vec3 pos(int v) const { return mesh.positions[v]; }
};

Plate plate(int n, unsigned seed = 7) {
  Plate p;
  p.n = n;
  p.mesh = test::height_field(n, n, 1.0, 1.0, [](double, double) { return 0.0; });
  p.topo = build_topology(p.mesh);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 0.02);
  p.similarity.resize(p.topo.edges.size());
  for (double& s : p.similarity) s = 1.0 - u(rng);
  p.geometric.assign(p.topo.edges.size(), 1.0);
  return p;
}

/// Edges with exactly one endpoint in `inside` become valley edges (similarity 0); edges with both
/// endpoints inside get the geometric factor `inner` (weights × inner² after normalization).
void cut(Plate& p, const std::function<bool(const Vec3&)>& inside, double inner) {
  for (size_t e = 0; e < p.topo.edges.size(); ++e) {
    const bool a = inside(p.pos(p.topo.edges[e][0])), b = inside(p.pos(p.topo.edges[e][1]));
    if (a != b) p.similarity[e] = 0.0;
    if (a && b) p.geometric[e] = inner;
  }
}

PropagationWeights weights_of(const Plate& p) {
  return propagation_weights(p.topo, p.similarity, WeightOptions{}, {}, p.geometric);
}

/// Every vertex colored, every row a convex combination.
void expect_valid(const LabelProbabilities& r, int n) {
  ASSERT_EQ(r.uncolored, 0);
  for (int v = 0; v < n; ++v) {
    ASSERT_TRUE(r.colored[v]) << v;
    double sum = 0;
    for (int k = 0; k < r.num_labels; ++k) {
      const double x = r.p[size_t(v) * r.num_labels + k];
      ASSERT_TRUE(std::isfinite(x)) << v;
      ASSERT_GE(x, 0.0);
      ASSERT_LE(x, 1.0);
      sum += x;
    }
    ASSERT_NEAR(sum, 1.0, 1e-6) << "vertex " << v;
  }
}

double max_difference(const LabelProbabilities& a, const LabelProbabilities& b) {
  double d = 0;
  for (size_t i = 0; i < a.p.size(); ++i) d = std::max(d, std::abs(a.p[i] - b.p[i]));
  return d;
}

LabelProbabilities from_scratch(const Plate& p, const PropagationWeights& w, const std::vector<int>& vertices,
                                const std::vector<int>& labels, int K) {
  PropagationOptions o;
  o.incremental = false;
  LabelPropagator fresh(p.topo, p.mesh.num_vertices(), w, o);
  return fresh.solve(vertices, labels, K);
}

TEST(Connectivity, WeightsStayAboveARelativeFloor) {
  Plate p = plate(20);
  cut(p, [](const Vec3& x) { return std::abs(x.x() - 0.5) < 0.2 && std::abs(x.y() - 0.5) < 0.2; }, 1e4);
  const PropagationWeights w = weights_of(p);
  std::vector<double> sorted = w.edge;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  const double floor = WeightOptions{}.min_weight * median;
  for (double x : w.edge) EXPECT_GE(x, floor * (1 - 1e-12));
  // The valley edges sit at the floor, a millionth of the largest weight beside them: the
  // penalties still separate the region.
  for (size_t e = 0; e < w.edge.size(); ++e) {
    double beside = 0;
    for (int v : p.topo.edges[e])
      for (int r = p.topo.ring_offset[v]; r < p.topo.ring_offset[v + 1]; ++r)
        beside = std::max(beside, w.edge[p.topo.ring_edge[r]]);
    EXPECT_GE(w.edge[e], WeightOptions{}.min_weight * beside * (1 - 1e-12));
    if (p.similarity[e] == 0.0) {
      EXPECT_LT(w.edge[e], 1e-5 * beside);
    }
  }
  WeightOptions zero;
  zero.min_weight = 0;
  EXPECT_THROW(propagation_weights(p.topo, p.similarity, zero, {}, p.geometric), InputError);
}

TEST(Connectivity, RegionEnclosedByAClosedValleyWithoutAStroke) {
  Plate p = plate(30);
  auto inside = [](const Vec3& x) { return std::abs(x.x() - 0.5) < 0.2 && std::abs(x.y() - 0.5) < 0.2; };
  cut(p, inside, 1e4);
  const PropagationWeights w = weights_of(p);
  LabelPropagator prop(p.topo, p.mesh.num_vertices(), w);
  const std::vector<int> cv = {p.vertex(0, 0), p.vertex(30, 30)}, cl = {0, 1};
  const LabelProbabilities r = prop.solve(cv, cl, 2);
  expect_valid(r, p.mesh.num_vertices());
  // The enclosed region is one strongly joined block: it takes one mixture of the colors around
  // it, the same at every vertex, and by symmetry of the strokes about the diagonal close to ½.
  double lo = 1, hi = 0;
  for (int v = 0; v < p.mesh.num_vertices(); ++v)
    if (inside(p.pos(v))) lo = std::min(lo, r.p[2 * v]), hi = std::max(hi, r.p[2 * v]);
  EXPECT_LT(hi - lo, 1e-3);
  EXPECT_NEAR(0.5 * (lo + hi), 0.5, 0.1);
  // A stroke inside colors the region (an update of the factorization above), and removing it
  // again returns the first result; both match from-scratch solves.
  const int center = p.vertex(15, 15);
  const std::vector<int> cv2 = {p.vertex(0, 0), center, p.vertex(30, 30)}, cl2 = {0, 1, 1};
  const LabelProbabilities r2 = prop.solve(cv2, cl2, 2);
  expect_valid(r2, p.mesh.num_vertices());
  EXPECT_LT(max_difference(r2, from_scratch(p, w, cv2, cl2, 2)), 1e-6);
  EXPECT_GT(r2.p[2 * p.vertex(12, 12) + 1], 0.99);  // the valley holds the stroke's color inside
  const LabelProbabilities r3 = prop.solve(cv, cl, 2);
  EXPECT_LT(max_difference(r3, r), 1e-6);
}

TEST(Connectivity, RegionCutOffByAClosedValleyUnderBothCutOffOptions) {
  // The square region is joined to the rest only through valley edges (ŝ = 0). Both options
  // color it; the fallback gives its edges to the outside the unpenalized weight exp(−((1 −
  // s)/c)^1.5), c = 3 × median(1 − ŝ), computed here from the defaults.
  Plate p = plate(30);
  auto inside = [](const Vec3& x) { return std::abs(x.x() - 0.5) < 0.2 && std::abs(x.y() - 0.5) < 0.2; };
  const std::vector<double> s = p.similarity;
  cut(p, inside, 1.0);
  const std::vector<double>& shat = p.similarity;
  std::vector<double> gap(shat.size());
  for (size_t e = 0; e < shat.size(); ++e) gap[e] = 1.0 - shat[e];
  std::nth_element(gap.begin(), gap.begin() + gap.size() / 2, gap.end());
  const WeightOptions defaults;
  const double c = defaults.global_scale * gap[gap.size() / 2];
  const int nv = p.mesh.num_vertices();
  const std::vector<int> cv = {p.vertex(0, 0), p.vertex(30, 30)}, cl = {0, 1};
  for (CutOffRegions option : {CutOffRegions::Floor, CutOffRegions::UnpenalizedFallback}) {
    SCOPED_TRACE(option == CutOffRegions::Floor ? "floor" : "unpenalized fallback");
    WeightOptions o;
    o.cut_off_regions = option;
    const PropagationWeights w = propagation_weights(p.topo, shat, o, {}, p.geometric, s);
    // The region is what the penalized weights cut off.
    const std::vector<int> region = cut_off_regions(
        p.topo, propagation_weights(p.topo, shat, WeightOptions{}, {}, p.geometric).edge, defaults.island_cutoff);
    for (int v = 0; v < nv; ++v) {
      ASSERT_EQ(region[v] >= 0, inside(p.pos(v))) << v;
      if (region[v] >= 0) {
        ASSERT_EQ(region[v], region[p.vertex(15, 15)]) << v;
      }
    }
    for (size_t e = 0; e < p.topo.edges.size(); ++e) {
      const bool a = inside(p.pos(p.topo.edges[e][0])), b = inside(p.pos(p.topo.edges[e][1]));
      if (a == b) continue;
      const double unpenalized = std::exp(-std::pow((1.0 - s[e]) / c, defaults.global_power));
      if (option == CutOffRegions::UnpenalizedFallback) {
        EXPECT_NEAR(w.edge[e], unpenalized, 1e-12 * unpenalized) << e;
      } else {
        EXPECT_LT(w.edge[e], 1e-5 * unpenalized) << e;  // the floor: the valley still separates
      }
    }
    LabelPropagator prop(p.topo, nv, w);
    const LabelProbabilities r = prop.solve(cv, cl, 2);
    expect_valid(r, nv);
    double lo = 1, hi = 0;
    for (int v = 0; v < nv; ++v)
      if (inside(p.pos(v))) lo = std::min(lo, r.p[2 * v]), hi = std::max(hi, r.p[2 * v]);
    EXPECT_NEAR(0.5 * (lo + hi), 0.5, 0.1);  // strokes symmetric about the diagonal
    EXPECT_LT(max_difference(r, from_scratch(p, w, cv, cl, 2)), 1e-6);
  }
}

TEST(Connectivity, ValleyAcrossAThinNeck) {
  // Two lobes joined by a neck one cell wide; the valley crosses the neck at x = 0.5.
  Plate full = plate(40);
  const double h = 1.0 / 40;
  auto keep = [&](const Vec3& c) { return c.x() < 0.4 || c.x() > 0.6 || std::abs(c.y() - 0.5) < 0.6 * h; };
  std::vector<Tri> tris;
  for (const Tri& t : full.mesh.triangles) {
    const Vec3 c = (full.pos(t[0]) + full.pos(t[1]) + full.pos(t[2])) / 3;
    if (keep(c)) tris.push_back(t);
  }
  Plate p;
  p.n = 40;
  p.mesh = Mesh::from_triangles(full.mesh.positions, tris);
  p.topo = build_topology(p.mesh);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 0.02);
  p.similarity.resize(p.topo.edges.size());
  for (double& s : p.similarity) s = 1.0 - u(rng);
  p.geometric.assign(p.topo.edges.size(), 1.0);
  cut(p, [](const Vec3& x) { return x.x() > 0.5; }, 1e4);  // the right lobe: strong inside, cut at the neck
  const PropagationWeights w = weights_of(p);
  const int nv = p.mesh.num_vertices();
  // The right lobe's weights are 1e8 times the left's: rounding grows with that contrast.
  const double tol = 1e-4;
  int ncomp = 0;
  const std::vector<int> comp = connected_components(p.topo, {}, &ncomp);
  // Strokes on the left lobe only: the right one is reached through the neck.
  const std::vector<int> cv = {full.vertex(2, 2), full.vertex(2, 38)}, cl = {0, 1};
  LabelPropagator prop(p.topo, nv, w);
  prop.prefactor();  // the first solve is an update of the prefactored base
  const LabelProbabilities r = prop.solve(cv, cl, 2);
  // Vertices of removed triangles are isolated: their own components, uncolored. Every vertex of
  // the lobes and the neck is colored.
  for (int v = 0; v < nv; ++v) {
    if (p.topo.degree(v) == 0) continue;
    ASSERT_TRUE(r.colored[v]) << v;
    ASSERT_NEAR(r.p[2 * v] + r.p[2 * v + 1], 1.0, tol) << v;
  }
  EXPECT_EQ(comp[full.vertex(38, 20)], comp[cv[0]]);
  EXPECT_LT(max_difference(r, from_scratch(p, w, cv, cl, 2)), tol);
  // A stroke on the right lobe, then its removal, then a rebase: each matches a fresh solve.
  const std::vector<int> cv2 = {full.vertex(2, 2), full.vertex(2, 38), full.vertex(38, 20)}, cl2 = {0, 1, 0};
  const LabelProbabilities r2 = prop.solve(cv2, cl2, 2);
  EXPECT_LT(max_difference(r2, from_scratch(p, w, cv2, cl2, 2)), tol);
  prop.rebase();
  const LabelProbabilities r3 = prop.solve(cv, cl, 2);
  EXPECT_LT(max_difference(r3, r), tol);
}

TEST(Connectivity, TwoValleysOneVertexApart) {
  // The column of vertices at i = 15 is joined to both sides only through valley edges.
  Plate p = plate(30);
  const double x15 = 15.0 / 30;
  cut(p, [&](const Vec3& x) { return std::abs(x.x() - x15) < 1e-9; }, 1e4);
  const PropagationWeights w = weights_of(p);
  const int nv = p.mesh.num_vertices();
  LabelPropagator prop(p.topo, nv, w);
  const std::vector<int> cv = {p.vertex(0, 15), p.vertex(30, 15)}, cl = {0, 1};
  const LabelProbabilities r = prop.solve(cv, cl, 2);
  expect_valid(r, nv);
  EXPECT_LT(max_difference(r, from_scratch(p, w, cv, cl, 2)), 1e-6);
  // Strokes on the column, relabeled, removed: every path matches a fresh solve.
  std::vector<int> cv2 = cv, cl2 = cl;
  for (int j = 5; j < 25; ++j) cv2.push_back(p.vertex(15, j)), cl2.push_back(0);
  for (const auto& [vs, ls] : {std::pair{cv2, cl2}, std::pair{cv2, std::vector<int>(cv2.size(), 1)},
                               std::pair{cv, cl}}) {
    std::vector<int> labels = ls;
    labels[0] = 0;  // keep both labels present
    const LabelProbabilities q = prop.solve(vs, labels, 2);
    expect_valid(q, nv);
    EXPECT_LT(max_difference(q, from_scratch(p, w, vs, labels, 2)), 1e-6);
  }
}

Scribbles two_strokes(const Mesh& m, int a, int b) {
  std::ostringstream js;
  js << R"({"format": "polychrome-scribbles", "version": 1, "strokes": [)"
     << R"({"color": "#ff0000", "points": [{"vertex": )" << a << R"(}]},)"
     << R"({"color": "#0000ff", "points": [{"vertex": )" << b << R"(}]}]})";
  Scribbles s = parse_scribbles(js.str());
  validate_scribbles(s, m, "<test>");
  return s;
}

TEST(Connectivity, FeatureLinesEnclosingARegionWithoutAStroke) {
  // A bumpy plate; hand-drawn feature lines (the triangles of a square ring) enclose a region
  // without a stroke. The full method colors all of it, before and after the lines change.
  const int n = 40;
  Mesh m = test::height_field(n, n, 1.0, 1.0,
                              [](double x, double y) { return 0.02 * std::sin(9 * x) * std::cos(7 * y); });
  ColorizerOptions o;
  o.method = Method::Full;
  Colorizer c(m, o);
  std::vector<int> ring;
  for (int t = 0; t < m.num_triangles(); ++t) {
    Vec3 g = Vec3::Zero();
    for (int v : m.triangles[t]) g += m.positions[v] / 3;
    const double d = std::max(std::abs(g.x() - 0.5), std::abs(g.y() - 0.5));
    if (d > 0.2 && d < 0.2 + 1.5 / n) ring.push_back(t);
  }
  const Scribbles s = two_strokes(m, 0, m.num_vertices() - 1);
  for (int round = 0; round < 3; ++round) {
    c.set_feature_triangles(round == 1 ? std::vector<int>{} : ring);
    const Coloring col = c.colorize(s);
    EXPECT_EQ(col.uncolored_vertices, 0);
    for (int v = 0; v < m.num_vertices(); ++v) ASSERT_GE(col.vertex_labels[v], 0) << "round " << round << " vertex " << v;
  }
  // The field itself: every vertex of the plate has a defined solve (finite values).
  std::vector<char> valley(m.num_triangles(), 0);
  for (int t : ring) valley[t] = 1;
  const FeatureLineField f = feature_line_field(m, build_topology(m), valley);
  EXPECT_GT(f.fixed_vertices, 0);
  for (const Vec3& x : f.field) EXPECT_TRUE(x.allFinite());
}

TEST(Connectivity, PsbMesh351) {
  // The bearing that failed with "the propagation matrix is not positive definite" under the
  // strokes of ../shared/tools/psb_eval.py.
  const std::string mesh_path = test::shared_data("psb/off/351.off");
  const std::string tools = std::string(POLYCHROME_SHARED_DIR) + "/tools";
  if (mesh_path.empty() || !test::file_exists(tools + "/psb_eval.py"))
    GTEST_SKIP() << "../shared/data/psb (PSB mesh 351) or ../shared/tools is absent";
  const std::string dir = test::temp_dir();
  const std::string json = dir + "/351.json";
  const std::string cmd = "/usr/bin/python3 -c \"import sys, json; sys.path.insert(0, '" + tools +
                          "'); import psb_eval as p; d = '" + test::shared_data("psb") +
                          "'; V, F = p.read_off(d + '/off/351.off'); gt = p.read_labels(p.first_seg(d, 351), "
                          "len(F)); js, _ = p.scribble_json(p.make_strokes(V, F, gt)); json.dump(js, open('" +
                          json + "', 'w'))\"";
  if (test::run(cmd) != 0) GTEST_SKIP() << "psb_eval.py could not make the strokes (python3-numpy/scipy missing?)";
  const Mesh mesh = read_mesh(mesh_path);
  const Scribbles s = read_scribbles(json);
  for (Method method : {Method::Full, Method::Basic}) {
    ColorizerOptions o;
    o.method = method;
    Colorizer c(mesh, o);
    const Coloring col = c.colorize(s);
    EXPECT_EQ(col.uncolored_vertices, 0);
    for (int v = 0; v < mesh.num_vertices(); ++v) ASSERT_GE(col.vertex_labels[v], 0) << v;
    // Each stroke alone (half the strokes removed): one label colors everything.
    for (size_t k = 0; k < s.strokes.size(); ++k) {
      Scribbles one = s;
      one.strokes = {s.strokes[k]};
      const Coloring c1 = c.colorize(one);
      for (int v = 0; v < mesh.num_vertices(); ++v) ASSERT_EQ(c1.vertex_labels[v], 0) << "stroke " << k << " vertex " << v;
    }
  }
}

}  // namespace
