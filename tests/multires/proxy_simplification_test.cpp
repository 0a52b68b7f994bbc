#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/memory_budget.h"
#include "polychrome/multires/proxy_budget.h"
#include "polychrome/multires/proxy_simplification.h"
#include "polychrome/topology.h"
#include "test_support.h"

using namespace polychrome;

namespace {

/// Two meshes in one: `a` then `b` shifted by `offset`.
Mesh join(const Mesh& a, const Mesh& b, const Vec3& offset) {
  std::vector<Vec3> p = a.positions;
  std::vector<Tri> t = a.triangles;
  for (const Vec3& x : b.positions) p.push_back(x + offset);
  for (const Tri& x : b.triangles) t.push_back({x[0] + a.num_vertices(), x[1] + a.num_vertices(), x[2] + a.num_vertices()});
  return Mesh::from_triangles(std::move(p), std::move(t));
}

}  // namespace

TEST(ProxySimplification, KeepsASubsetOfTheInputVerticesUnmovedNearTheTarget) {
  const Mesh m = test::icosphere(5);  // 20480 triangles
  ProxyOptions o;
  o.target_faces = 2000;
  const Proxy p = simplify_to_proxy(m, o);
  EXPECT_LE(p.mesh.num_triangles(), 2200);
  EXPECT_GE(p.mesh.num_triangles(), 1000);
  ASSERT_EQ(static_cast<int>(p.full_of.size()), p.mesh.num_vertices());
  ASSERT_EQ(static_cast<int>(p.proxy_of.size()), m.num_vertices());
  int kept = 0;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (p.proxy_of[v] >= 0) {
      ++kept;
      EXPECT_EQ(p.full_of[p.proxy_of[v]], v);
    }
  EXPECT_EQ(kept, p.mesh.num_vertices());
  for (int q = 0; q < p.mesh.num_vertices(); ++q) EXPECT_EQ(p.mesh.positions[q], m.positions[p.full_of[q]]);
  // Still a closed sphere: every edge has two triangles.
  const Topology topo = build_topology(p.mesh);
  for (int e = 0; e < topo.num_edges(); ++e) EXPECT_EQ(topo.edge_triangle_offset[e + 1] - topo.edge_triangle_offset[e], 2);
}

TEST(ProxySimplification, SmallComponentsDoNotVanish) {
  // A big sphere and a tiny one: meshopt alone collapses the tiny sphere (80 triangles) away
  // while reaching a 1% target over both.
  const Mesh m = join(test::icosphere(5), test::icosphere(1, 0.01), Vec3(5, 0, 0));
  ProxyOptions o;
  o.target_faces = 200;
  const Proxy p = simplify_to_proxy(m, o);
  int tiny = 0;
  for (const Tri& t : p.mesh.triangles)
    if (p.mesh.positions[t[0]].x() > 4) ++tiny;
  EXPECT_GE(tiny, 4);
  int c = 0;
  connected_components(p.mesh, build_topology(p.mesh), &c);
  EXPECT_EQ(c, 2);
}

TEST(ProxySimplification, AMeshBelowTheTargetIsKeptWhole) {
  const Mesh m = test::icosphere(2);
  const Proxy p = simplify_to_proxy(m, {});
  EXPECT_EQ(p.mesh.num_triangles(), m.num_triangles());
  EXPECT_EQ(p.mesh.num_vertices(), m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(p.proxy_of[v], v);
}

TEST(ProxySimplification, RejectsATargetBelowOne) {
  ProxyOptions o;
  o.target_faces = 0;
  EXPECT_THROW(simplify_to_proxy(test::icosphere(1), o), InputError);
}

TEST(ProxyBudget, FullResolutionWhenItFitsElseTheLargestProxyThatFits) {
  const Mesh m = test::icosphere(5);  // 20480 triangles: about 54 MB at full resolution
  EXPECT_EQ(auto_proxy_faces(m, size_t(1) << 40), 0);
  ProxyBudgetOptions o;
  o.band_bytes = 0;
  o.bytes_per_triangle = 0;
  const int f = auto_proxy_faces(m, size_t(20) << 20, 8, o);  // 20 MB
  EXPECT_GT(f, 1000);
  EXPECT_LT(f, m.num_triangles());
  EXPECT_LE(estimated_pipeline_bytes(size_t(f) / 2, size_t(f)), size_t(20) << 20);
}
