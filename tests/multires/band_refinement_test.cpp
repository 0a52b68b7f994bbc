#include <cmath>
#include <cstdio>
#include <queue>

#include <gtest/gtest.h>

#include "polychrome/multires/proxy_colorizer.h"
#include "polychrome/topology.h"
#include "test_support.h"

using namespace polychrome;

namespace {

constexpr double kLatitude = 0.3;  // the groove's height z

/// A unit sphere (20480 faces) with a narrow groove around the latitude z = kLatitude (3 edges
/// wide, 5% deep): the border between a stroke at each pole belongs in the groove. The proxy
/// (1/32 of the faces) has edges about 6 input edges long.
Mesh grooved_sphere() {
  Mesh m = test::icosphere(5);
  for (Vec3& p : m.positions) p *= 1.0 - 0.05 * std::max(0.0, 1.0 - std::abs(p.z() - kLatitude) / 0.05);
  return m;
}

Constraints pole_strokes(const Mesh& m) {
  int top = 0, bottom = 0;
  for (int v = 1; v < m.num_vertices(); ++v) {
    if (m.positions[v].z() > m.positions[top].z()) top = v;
    if (m.positions[v].z() < m.positions[bottom].z()) bottom = v;
  }
  Constraints c;
  c.vertices = {std::min(top, bottom), std::max(top, bottom)};
  c.labels = {top < bottom ? 0 : 1, top < bottom ? 1 : 0};
  c.label_colors = {"#ff0000", "#00ff00"};
  c.label_rgb = {Vec3(1, 0, 0), Vec3(0, 1, 0)};
  return c;
}

/// Rings from every vertex to the nearest vertex of the border of `labels` (a vertex with a
/// neighbour of another label).
std::vector<int> rings_to_border(const Topology& topo, const std::vector<int>& labels) {
  const int nv = static_cast<int>(labels.size());
  std::vector<int> d(nv, -1);
  std::queue<int> q;
  for (int v = 0; v < nv; ++v)
    for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i)
      if (labels[topo.ring_vertex[i]] != labels[v] && d[v] < 0) d[v] = 0, q.push(v);
  while (!q.empty()) {
    const int v = q.front();
    q.pop();
    for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i)
      if (d[topo.ring_vertex[i]] < 0) d[topo.ring_vertex[i]] = d[v] + 1, q.push(topo.ring_vertex[i]);
  }
  return d;
}

}  // namespace

TEST(BandRefinement, ProxyPlusBandBordersAreWithinOneEdgeOfTheFullSolve) {
  const Mesh m = grooved_sphere();
  const Constraints c = pole_strokes(m);
  Colorizer full(m);
  const std::vector<int> want = full.solve(c).vertex_labels;
  const Topology topo = build_topology(m);
  const std::vector<int> dist = rings_to_border(topo, want);
  // The test's premise: the full solve puts the border in the groove.
  for (int v = 0; v < m.num_vertices(); ++v)
    if (dist[v] == 0) {
      EXPECT_NEAR(m.positions[v].z(), kLatitude, 0.08) << "vertex " << v;
    }

  ProxyPathOptions po;
  po.simplification.target_faces = m.num_triangles() / 32;
  ProxyColorizer proxy(m, {}, po);
  ASSERT_LE(proxy.proxy().mesh.num_triangles(), m.num_triangles() / 24);
  const std::vector<int> coarse = proxy.solve(c).vertex_labels;
  const std::vector<int> sharp = proxy.refine().vertex_labels;
  EXPECT_GT(proxy.band_stats().band_vertices, 0);
  EXPECT_LT(proxy.band_stats().band_vertices, m.num_vertices() / 2);
  int coarse_wrong = 0, sharp_wrong = 0, coarse_far = 0, sharp_far = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (coarse[v] != want[v]) ++coarse_wrong, coarse_far = std::max(coarse_far, dist[v]);
    if (sharp[v] != want[v]) ++sharp_wrong, sharp_far = std::max(sharp_far, dist[v]);
  }
  // Every vertex labeled otherwise than by the full solve is within one edge of its border (the
  // border runs through near ties along the groove's bottom: a vertex there can go either way),
  // and no farther than the proxy's own.
  EXPECT_LE(sharp_far, 1) << sharp_wrong << " vertices differ";
  EXPECT_LE(sharp_far, coarse_far);
  std::printf("labels differing from the full solve: proxy %d (up to %d rings from its border), proxy + band %d (%d)\n",
              coarse_wrong, coarse_far, sharp_wrong, sharp_far);

  // The band solved in chunks (slabs of at most 1000 vertices): the same bound.
  ProxyPathOptions chunked = po;
  chunked.band.max_chunk_vertices = 1000;
  ProxyColorizer pc2(m, {}, chunked);
  pc2.solve(c);
  const std::vector<int> pieces = pc2.refine().vertex_labels;
  ASSERT_GT(pc2.band_stats().band_vertices, 1000);  // more than one chunk
  int far = 0;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (pieces[v] != want[v]) far = std::max(far, dist[v]);
  EXPECT_LE(far, 1);
}

TEST(BandRefinement, OutsideTheBandNothingChangesAndStrokesKeepTheirLabels) {
  const Mesh m = grooved_sphere();
  const Constraints c = pole_strokes(m);
  ProxyPathOptions po;
  po.simplification.target_faces = m.num_triangles() / 32;
  ProxyColorizer proxy(m, {}, po);
  proxy.solve(c);
  const LabelProbabilities before = proxy.probabilities();
  proxy.refine();
  const LabelProbabilities& after = proxy.probabilities();
  const std::vector<char> band = border_band(m, before, po.band.margin, proxy.band_stats().rings);
  int changed_outside = 0, changed_inside = 0;
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int k = 0; k < 2; ++k) (band[v] ? changed_inside : changed_outside) += before.p[2 * v + k] != after.p[2 * v + k];
  EXPECT_EQ(changed_outside, 0);
  EXPECT_GT(changed_inside, 0);
  for (size_t i = 0; i < c.vertices.size(); ++i) EXPECT_EQ(after.p[2 * size_t(c.vertices[i]) + c.labels[i]], 1.0);
}
