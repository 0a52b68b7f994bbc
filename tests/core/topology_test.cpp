#include <gtest/gtest.h>

#include "polychrome/topology.h"
#include "test_support.h"

using namespace polychrome;

TEST(Topology, IcosphereEulerCharacteristicAndRings) {
  Mesh m = test::icosphere(2);
  Topology t = build_topology(m);
  // V − E + F = 2 on a sphere; every edge has exactly two triangles.
  EXPECT_EQ(m.num_vertices() - t.num_edges() + m.num_triangles(), 2);
  for (int e = 0; e < t.num_edges(); ++e) EXPECT_EQ(t.edge_triangle_offset[e + 1] - t.edge_triangle_offset[e], 2);
  for (int v = 0; v < m.num_vertices(); ++v) {
    for (int i = t.ring_offset[v]; i + 1 < t.ring_offset[v + 1]; ++i) EXPECT_LT(t.ring_vertex[i], t.ring_vertex[i + 1]);
    for (int i = t.ring_offset[v]; i < t.ring_offset[v + 1]; ++i) EXPECT_EQ(t.find_edge(v, t.ring_vertex[i]), t.ring_edge[i]);
  }
  EXPECT_EQ(t.find_edge(0, 0), -1);
}

TEST(Topology, TriangleEdgesAreOppositeCorners) {
  Mesh m = test::strip(3);
  Topology t = build_topology(m);
  for (int f = 0; f < m.num_triangles(); ++f)
    for (int k = 0; k < 3; ++k) {
      auto e = t.edges[t.triangle_edges[f][k]];
      int a = m.triangles[f][(k + 1) % 3], b = m.triangles[f][(k + 2) % 3];
      EXPECT_EQ(e[0], std::min(a, b));
      EXPECT_EQ(e[1], std::max(a, b));
    }
}

TEST(Topology, ComponentsCountIsolatedVertices) {
  Mesh m = test::strip(2);
  m.positions.push_back({9, 9, 9});  // isolated vertex
  Topology t = build_topology(m);
  int n = 0;
  auto c = connected_components(m, t, &n);
  EXPECT_EQ(n, 2);
  EXPECT_NE(c.back(), c.front());
}

TEST(Mesh, PolygonsAreFanTriangulatedAndTraceable) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {-1, 0.5, 0}};
  m.add_face({0, 1, 2, 3, 4});
  m.add_face({0, 1, 2});
  EXPECT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.num_triangles(), 4);
  EXPECT_EQ(m.triangle_face, (std::vector<int>{0, 0, 0, 1}));
  EXPECT_EQ(m.face_size(0), 5);
}
