// SurfaceLocator: the closest surface point is exact (equal to a brute-force search written
// independently here), degenerate triangles are handled, faces map to their triangles.
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "polychrome/scribbles/surface_locator.h"
#include "test_support.h"

using namespace polychrome;

namespace {

// Independent reference: the plane projection when it falls inside the triangle, else the
// closest point of the three edges (the minimum over the closed triangle either way).
double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

double triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  double d = std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
  const Vec3 n = (b - a).cross(c - a);
  const double n2 = n.squaredNorm();
  if (n2 > 1e-30) {
    const Vec3 q = p - n * (n.dot(p - a) / n2);
    // inside test by the signs of the sub-triangle normals
    const double s0 = n.dot((b - a).cross(q - a)), s1 = n.dot((c - b).cross(q - b)), s2 = n.dot((a - c).cross(q - c));
    if (s0 >= 0 && s1 >= 0 && s2 >= 0) d = std::min(d, (p - q).norm());
  }
  return d;
}

double brute_force(const Mesh& m, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Tri& t : m.triangles)
    best = std::min(best, triangle_distance(p, m.positions[t[0]], m.positions[t[1]], m.positions[t[2]]));
  return best;
}

void expect_exact(const Mesh& m, const std::vector<Vec3>& queries) {
  SurfaceLocator loc(m);
  for (const Vec3& p : queries) {
    const auto hit = loc.closest(p);
    ASSERT_GE(hit.triangle, 0);
    const double ref = brute_force(m, p);
    EXPECT_NEAR(hit.distance, ref, 1e-12) << p.transpose();
    // The barycentric coordinates describe the returned point, on the returned triangle.
    const Tri& t = m.triangles[hit.triangle];
    const Vec3 q = hit.bary[0] * m.positions[t[0]] + hit.bary[1] * m.positions[t[1]] + hit.bary[2] * m.positions[t[2]];
    EXPECT_NEAR((q - hit.point).norm(), 0.0, 1e-12);
    EXPECT_NEAR((p - q).norm(), ref, 1e-12);
    EXPECT_NEAR(hit.bary.sum(), 1.0, 1e-12);
    EXPECT_GE(hit.bary.minCoeff(), -1e-12);
    Vec3 bary;
    EXPECT_EQ(loc.closest_triangle(p, &bary), hit.triangle);
    EXPECT_EQ(bary, hit.bary);
  }
}

std::vector<Vec3> random_points(int n, const Vec3& lo, const Vec3& hi, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> pts;
  for (int i = 0; i < n; ++i) pts.push_back(lo + (hi - lo).cwiseProduct(Vec3(u(rng), u(rng), u(rng))));
  return pts;
}

}  // namespace

TEST(ClosestPointOnTriangle, KnownRegions) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Vec3 bary;
  EXPECT_TRUE(closest_point_on_triangle({0.25, 0.25, 5}, a, b, c, &bary).isApprox(Vec3(0.25, 0.25, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0.5, 0.25, 0.25)));
  EXPECT_EQ(closest_point_on_triangle({-1, -1, 0}, a, b, c, &bary), a);
  EXPECT_EQ(bary, Vec3(1, 0, 0));
  EXPECT_EQ(closest_point_on_triangle({3, -1, 2}, a, b, c, &bary), b);
  EXPECT_EQ(closest_point_on_triangle({-0.5, 4, -1}, a, b, c, &bary), c);
  EXPECT_TRUE(closest_point_on_triangle({0.5, -3, 1}, a, b, c, &bary).isApprox(Vec3(0.5, 0, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0.5, 0.5, 0)));
  EXPECT_TRUE(closest_point_on_triangle({-2, 0.75, 0}, a, b, c, &bary).isApprox(Vec3(0, 0.75, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0.25, 0, 0.75)));
  EXPECT_TRUE(closest_point_on_triangle({1, 1, 0}, a, b, c, &bary).isApprox(Vec3(0.5, 0.5, 0)));
  EXPECT_TRUE(bary.isApprox(Vec3(0, 0.5, 0.5)));
}

TEST(ClosestPointOnTriangle, DegenerateTriangles) {
  Vec3 bary;
  // Collinear, with the middle vertex last: the closest point is on the hull [0, 2] of the x axis.
  const Vec3 a(0, 0, 0), b(2, 0, 0), c(1, 0, 0);
  for (const Vec3& p : {Vec3(1.5, 1, 0), Vec3(-1, 1, 1), Vec3(3, 0, -2), Vec3(0.5, 0, 0), Vec3(1, 1e-9, 0)}) {
    const Vec3 q = closest_point_on_triangle(p, a, b, c, &bary);
    const Vec3 expect(std::clamp(p.x(), 0.0, 2.0), 0, 0);
    EXPECT_NEAR((q - expect).norm(), 0, 1e-14) << p.transpose();
    EXPECT_NEAR((bary[0] * a + bary[1] * b + bary[2] * c - q).norm(), 0, 1e-14);
    EXPECT_TRUE(std::isfinite(bary.sum()));
  }
  // All three corners equal.
  const Vec3 z(1, 2, 3);
  EXPECT_EQ(closest_point_on_triangle({5, 5, 5}, z, z, z, &bary), z);
  EXPECT_NEAR(bary.sum(), 1.0, 1e-15);
  // Two equal corners.
  const Vec3 q = closest_point_on_triangle({0.5, 1, 0}, a, a, Vec3(1, 0, 0), &bary);
  EXPECT_NEAR((q - Vec3(0.5, 0, 0)).norm(), 0, 1e-15);
}

TEST(SurfaceLocator, ExactOnIcosphere) {
  const Mesh m = test::icosphere(3);
  // Inside, on and outside the sphere, including near the centre where many triangles tie.
  expect_exact(m, random_points(1000, Vec3::Constant(-1.6), Vec3::Constant(1.6), 1));
}

TEST(SurfaceLocator, ExactOnTorus) {
  const Mesh m = test::torus(2.0, 0.5, 48, 24);
  expect_exact(m, random_points(1000, Vec3(-3, -3, -1.2), Vec3(3, 3, 1.2), 2));
}

TEST(SurfaceLocator, ExactWithDegenerateAndSliverTriangles) {
  Mesh m = test::height_field(12, 12, 1, 1, [](double x, double y) { return 0.2 * std::sin(6 * x) * y; });
  // Zero-area triangles (collinear, repeated vertex) and long slivers above the plate.
  const int n = m.num_vertices();
  m.positions.push_back({0.5, 0.5, 0.5});
  m.positions.push_back({0.7, 0.5, 0.5});
  m.positions.push_back({0.9, 0.5, 0.5});
  m.positions.push_back({-2, 0.3, 0.8});
  m.positions.push_back({3, 0.31, 0.8});
  m.add_face({n, n + 1, n + 2});
  m.add_face({n, n, n + 1});
  m.add_face({n + 2, n + 2, n + 2});
  m.add_face({n + 3, n + 4, n});
  expect_exact(m, random_points(1000, Vec3(-2.5, -0.5, -0.5), Vec3(3.5, 1.5, 1.5), 3));
}

TEST(SurfaceLocator, EmptyMeshAndNonFiniteQueries) {
  Mesh empty;
  SurfaceLocator none(empty);
  Vec3 bary(9, 9, 9);
  EXPECT_EQ(none.closest_triangle(Vec3::Zero(), &bary), -1);
  SurfaceLocator loc(test::strip(3));
  EXPECT_EQ(loc.closest_triangle(Vec3(std::numeric_limits<double>::quiet_NaN(), 0, 0), &bary), -1);
  EXPECT_EQ(loc.closest(Vec3(std::numeric_limits<double>::infinity(), 0, 0)).triangle, -1);
  EXPECT_GE(loc.closest_triangle(Vec3(1e14, -1e14, 1e14), &bary), 0);
}

TEST(SurfaceLocator, MapsFacesToTheirTriangles) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}, {2, 1, 0}, {3, 0.5, 0}};
  m.add_face({0, 1, 2, 3});        // quad: triangles 0, 1
  m.add_face({1, 4, 6, 5, 2});     // pentagon: triangles 2, 3, 4
  SurfaceLocator loc(m);
  EXPECT_EQ(loc.num_face_triangles(0), 2);
  EXPECT_EQ(loc.num_face_triangles(1), 3);
  EXPECT_EQ(loc.face_triangle(0, 1), 1);
  EXPECT_EQ(loc.face_triangle(1, 0), 2);
  EXPECT_EQ(loc.face_triangle(1, 3), -1);
  EXPECT_EQ(loc.num_face_triangles(2), 0);
  EXPECT_EQ(loc.num_face_triangles(-1), 0);
}
