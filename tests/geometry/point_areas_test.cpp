#include "polychrome/geometry/point_areas.h"

#include <cmath>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "test_support.h"

namespace polychrome {
namespace {

double triangle_area(const Mesh& m, int t) {
  const Tri& f = m.triangles[t];
  return 0.5 * (m.positions[f[1]] - m.positions[f[0]]).cross(m.positions[f[2]] - m.positions[f[0]]).norm();
}

TEST(PointAreas, EquilateralThirds) {
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0.5, std::sqrt(3.0) / 2, 0}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}});
  auto pa = point_areas(m, build_topology(m));
  const double a = std::sqrt(3.0) / 4;
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(pa.corner[0][j], a / 3, 1e-15);
}

TEST(PointAreas, RightIsoscelesObtuseRule) {
  // Right angle at corner 0, legs 1: corners 1 and 2 get ⅛·1·tan 45° = 1/8, corner 0 the rest.
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}});
  auto pa = point_areas(m, build_topology(m));
  EXPECT_NEAR(pa.corner[0][1], 0.125, 1e-15);
  EXPECT_NEAR(pa.corner[0][2], 0.125, 1e-15);
  EXPECT_NEAR(pa.corner[0][0], 0.25, 1e-15);
}

TEST(PointAreas, ObtuseTriangle) {
  // Obtuse at corner 2 (apex low): corner 0 gets ⅛ l02² tan(angle0).
  std::vector<Vec3> p = {{0, 0, 0}, {4, 0, 0}, {2, 0.5, 0}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}});
  auto pa = point_areas(m, build_topology(m));
  const double l2 = 4 + 0.25, tan0 = 0.5 / 2;
  EXPECT_NEAR(pa.corner[0][0], l2 * tan0 / 8, 1e-14);
  EXPECT_NEAR(pa.corner[0][1], l2 * tan0 / 8, 1e-14);
  EXPECT_NEAR(pa.corner[0][2], 1.0 - 2 * l2 * tan0 / 8, 1e-14);
  for (double c : pa.corner[0]) EXPECT_GT(c, 0);
}

TEST(PointAreas, SumsToSurfaceArea) {
  for (const Mesh& m : {test::icosphere(3, 1.5), test::torus(1, 0.3, 40, 17), test::cylinder(1, 2, 30, 7)}) {
    Topology t = build_topology(m);
    auto pa = point_areas(m, t);
    double total = 0, sum_v = 0;
    for (int f = 0; f < m.num_triangles(); ++f) {
      total += triangle_area(m, f);
      EXPECT_NEAR(pa.corner[f][0] + pa.corner[f][1] + pa.corner[f][2], triangle_area(m, f), 1e-12);
    }
    for (double a : pa.vertex) {
      EXPECT_GT(a, 0);
      sum_v += a;
    }
    EXPECT_NEAR(sum_v, total, 1e-10 * total);
  }
}

TEST(PointAreas, DegenerateTrianglesGetZero) {
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {7, 7, 7}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}, {0, 0, 1}});
  auto pa = point_areas(m, build_topology(m));
  for (auto& c : pa.corner)
    for (double a : c) EXPECT_EQ(a, 0.0);
  for (double a : pa.vertex) EXPECT_EQ(a, 0.0);
}

}  // namespace
}  // namespace polychrome
