#include "polychrome/geometry/normals.h"

#include <cmath>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "test_support.h"

namespace polychrome {
namespace {

TEST(VertexNormals, SphereNormalsAreRadial) {
  Mesh m = test::icosphere(3, 2.0);
  Topology t = build_topology(m);
  auto n = vertex_normals(m, t);
  ASSERT_EQ(n.size(), m.positions.size());
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_NEAR(n[v].norm(), 1.0, 1e-12);
    EXPECT_GT(n[v].dot(m.positions[v].normalized()), 0.9999) << v;
  }
}

TEST(VertexNormals, PlaneNormalsAreUp) {
  Mesh m = test::height_field(5, 4, 1.0, 1.0, [](double, double) { return 0.0; });
  Topology t = build_topology(m);
  for (const Vec3& n : vertex_normals(m, t)) EXPECT_NEAR((n - Vec3(0, 0, 1)).norm(), 0.0, 1e-12);
}

TEST(VertexNormals, MaxWeightsFavourShortEdges) {
  // Two triangles at a right angle sharing vertex 0; the small one (edges 0.1) should dominate
  // with Max weights (its normal/|e|^4 is 100x larger), area weighting would favour the big one.
  std::vector<Vec3> p = {{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}, {0, 0, -1}, {0, 1, 0}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}, {0, 3, 4}});
  Topology t = build_topology(m);
  auto n = vertex_normals(m, t);
  // Small triangle normal +z, big triangle normal: (0,0,-1)x(0,1,0) = (1,0,0).
  EXPECT_GT(n[0].z(), 0.99);
  EXPECT_NEAR(n[0].norm(), 1.0, 1e-12);
}

TEST(VertexNormals, DegenerateAndIsolatedFallBack) {
  // Vertex 3 isolated; triangle (4,5,6) has zero area; vertex 7 only on a repeated-index triangle.
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {5, 5, 5}, {0, 0, 1}, {1, 0, 1}, {2, 0, 1}, {3, 3, 3}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}, {4, 5, 6}, {7, 7, 0}});
  Topology t = build_topology(m);
  auto n = vertex_normals(m, t);
  for (const Vec3& q : n) {
    EXPECT_TRUE(q.allFinite());
    EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  }
  EXPECT_EQ(n[3], Vec3(0, 0, 1));
  EXPECT_EQ(n[5], Vec3(0, 0, 1));
  EXPECT_GT(n[1].z(), 0.999);
}

TEST(VertexNormals, RejectsForeignTopology) {
  Mesh a = test::icosphere(1), b = test::icosphere(2);
  Topology tb = build_topology(b);
  EXPECT_THROW(vertex_normals(a, tb), InputError);
}

}  // namespace
}  // namespace polychrome
