// stroke_triangles: where each kind of point lands, and the walk between points is a
// contiguous chain of triangles along the surface.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "polychrome/scribbles/stroke_triangles.h"
#include "polychrome/topology.h"
#include "test_support.h"

using namespace polychrome;

namespace {

ScribblePoint at(const Vec3& p) {
  ScribblePoint s;
  s.kind = ScribblePoint::Kind::Position;
  s.position = p;
  return s;
}

ScribblePoint vertex(int v) {
  ScribblePoint s;
  s.kind = ScribblePoint::Kind::Vertex;
  s.vertex = v;
  return s;
}

ScribblePoint face(int f, double a, double b, double c) {
  ScribblePoint s;
  s.kind = ScribblePoint::Kind::Face;
  s.face = f;
  s.bary = {a, b, c};
  return s;
}

bool share_vertex(const Mesh& m, int s, int t) {
  for (int a : m.triangles[s])
    for (int b : m.triangles[t])
      if (a == b) return true;
  return false;
}

void expect_chain(const Mesh& m, const std::vector<int>& tris) {
  for (std::size_t i = 0; i + 1 < tris.size(); ++i) {
    EXPECT_NE(tris[i], tris[i + 1]) << "consecutive duplicate at " << i;
    EXPECT_TRUE(share_vertex(m, tris[i], tris[i + 1])) << "gap between " << tris[i] << " and " << tris[i + 1];
  }
}

}  // namespace

TEST(StrokeTriangles, FarPointsOnAPlateGiveAContiguousChainAlongTheSegment) {
  const double h = 0.1;
  const Mesh m = test::height_field(40, 40, 1, 1, [&](double x, double y) { return h * std::sin(3 * x + 2 * y); });
  const Topology topo = build_topology(m);
  SurfaceLocator loc(m);
  const Vec3 a(0.03, 0.05, h * std::sin(3 * 0.03 + 2 * 0.05)), b(0.97, 0.9, h * std::sin(3 * 0.97 + 2 * 0.9));
  const auto tris = stroke_triangles(m, topo, loc, {at(a), at(b)});
  ASSERT_GE(tris.size(), 40u);  // ≥ one per column crossed
  EXPECT_EQ(tris.front(), loc.closest_triangle(a, nullptr));
  EXPECT_EQ(tris.back(), loc.closest_triangle(b, nullptr));
  expect_chain(m, tris);
  // Every triangle lies along the segment (in the xy projection), within about one cell.
  const Eigen::Vector2d a2 = a.head<2>(), d = (b - a).head<2>();
  for (int t : tris) {
    Eigen::Vector2d c = Eigen::Vector2d::Zero();
    for (int v : m.triangles[t]) c += m.positions[v].head<2>() / 3.0;
    const double s = std::clamp((c - a2).dot(d) / d.squaredNorm(), 0.0, 1.0);
    EXPECT_LT((c - a2 - s * d).norm(), 1.5 / 40) << "triangle " << t;
  }
  // No triangle is listed twice on a straight stroke.
  EXPECT_EQ(std::set<int>(tris.begin(), tris.end()).size(), tris.size());
}

TEST(StrokeTriangles, BridgesAcrossACurvedSurface) {
  // The chord between two far points of a sphere passes through its interior: the snapped
  // samples jump, and the gap is bridged along the surface.
  const Mesh m = test::icosphere(3);
  const Topology topo = build_topology(m);
  SurfaceLocator loc(m);
  const Vec3 a = Vec3(1, 0.1, 0.2).normalized(), b = Vec3(-1, 0.2, -0.1).normalized();
  const auto tris = stroke_triangles(m, topo, loc, {at(a), at(b)});
  EXPECT_EQ(tris.front(), loc.closest_triangle(a, nullptr));
  EXPECT_EQ(tris.back(), loc.closest_triangle(b, nullptr));
  expect_chain(m, tris);
  // A shortest surface path from a to b is half a great circle (length π): about π / edge steps.
  EXPECT_GT(tris.size(), 10u);
  EXPECT_LT(tris.size(), 200u);
}

TEST(StrokeTriangles, FacePointsUseTheFirstFanTriangle) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}};
  m.add_face({0, 1, 2, 3});  // triangles 0 = (0,1,2), 1 = (0,2,3)
  m.add_face({1, 4, 5, 2});  // triangles 2 = (1,4,5), 3 = (1,5,2)
  const Topology topo = build_topology(m);
  SurfaceLocator loc(m);
  EXPECT_EQ(stroke_triangles(m, topo, loc, {face(0, 0.2, 0.5, 0.3)}), std::vector<int>{0});
  EXPECT_EQ(stroke_triangles(m, topo, loc, {face(1, 0.1, 0.1, 0.8)}), std::vector<int>{2});
  // From the first quad to the second: a chain that ends in the second face.
  const auto tris = stroke_triangles(m, topo, loc, {face(0, 0.1, 0.8, 0.1), face(1, 0.1, 0.8, 0.1)});
  EXPECT_EQ(tris.front(), 0);
  EXPECT_EQ(tris.back(), 2);
  expect_chain(m, tris);
  // Out-of-range faces are skipped (validate_scribbles reports them).
  EXPECT_TRUE(stroke_triangles(m, topo, loc, {face(7, 1, 0, 0)}).empty());
}

TEST(StrokeTriangles, VertexPointsAndIsolatedVertices) {
  Mesh m = test::strip(4);  // vertices 0..4 on y = 0, 5..9 on y = 1
  m.positions.push_back({50, 50, 50});  // isolated vertex 10
  const Topology topo = build_topology(m);
  SurfaceLocator loc(m);
  auto single = stroke_triangles(m, topo, loc, {vertex(2)});
  ASSERT_EQ(single.size(), 1u);
  const Tri& t = m.triangles[single[0]];
  EXPECT_TRUE(t[0] == 2 || t[1] == 2 || t[2] == 2);
  EXPECT_TRUE(stroke_triangles(m, topo, loc, {vertex(10)}).empty());
  // The isolated vertex in the middle of a stroke is ignored; the rest is walked.
  const auto tris = stroke_triangles(m, topo, loc, {vertex(0), vertex(10), vertex(4)});
  ASSERT_FALSE(tris.empty());
  expect_chain(m, tris);
  auto has = [&](int tri, int v) { return m.triangles[tri][0] == v || m.triangles[tri][1] == v || m.triangles[tri][2] == v; };
  EXPECT_TRUE(has(tris.front(), 0));
  EXPECT_TRUE(has(tris.back(), 4));
  EXPECT_TRUE(stroke_triangles(m, topo, loc, {}).empty());
}

TEST(StrokeTriangles, DisconnectedPiecesDoNotHang) {
  // Two separate spheres: the gap between them cannot be bridged; both ends are still there.
  Mesh a = test::icosphere(2), b = test::icosphere(2);
  Mesh m = a;
  const int n = a.num_vertices();
  for (const Vec3& p : b.positions) m.positions.push_back(p + Vec3(5, 0, 0));
  for (const Tri& t : b.triangles) m.add_face({t[0] + n, t[1] + n, t[2] + n});
  const Topology topo = build_topology(m);
  SurfaceLocator loc(m);
  const auto tris = stroke_triangles(m, topo, loc, {at({1, 0, 0}), at({4, 0, 0})});
  ASSERT_GE(tris.size(), 2u);
  EXPECT_LT(tris.front(), a.num_triangles());
  EXPECT_GE(tris.back(), a.num_triangles());
}
