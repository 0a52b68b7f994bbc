#include "polychrome/geometry/curvature.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "polychrome/geometry/normals.h"
#include "polychrome/error.h"
#include "test_support.h"

namespace polychrome {
namespace {

Curvature curvature_of(const Mesh& m, bool derivatives = true) {
  Topology t = build_topology(m);
  CurvatureOptions o;
  o.derivatives = derivatives;
  return principal_curvatures(m, t, vertex_normals(m, t), o);
}

TEST(Curvature, SphereIsUmbilicOneOverR) {
  const double r = 2.0;
  Mesh m = test::icosphere(4, r);
  Curvature c = curvature_of(m);
  auto H = mean_curvature(c);
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_NEAR(H[v], 1 / r, 0.03 / r) << v;
    EXPECT_NEAR(c.k1[v], 1 / r, 0.03 / r) << v;
    EXPECT_NEAR(c.k2[v], 1 / r, 0.03 / r) << v;
    EXPECT_GE(std::fabs(c.k1[v]), std::fabs(c.k2[v]));
  }
}

TEST(Curvature, InwardSphereIsNegative) {
  Mesh m = test::icosphere(3, 1.0);
  for (Tri& t : m.triangles) std::swap(t[1], t[2]);
  Curvature c = curvature_of(m, false);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_NEAR(c.k1[v], -1.0, 0.03);
}

TEST(Curvature, CylinderAwayFromBoundary) {
  const double r = 1.5;
  const int nu = 64, nv = 20;
  Mesh m = test::cylinder(r, 2 * M_PI * r / nu * nv, nu, nv);
  Curvature c = curvature_of(m);
  auto H = mean_curvature(c);
  for (int j = 2; j <= nv - 2; ++j)
    for (int i = 0; i < nu; ++i) {
      const int v = j * nu + i;
      EXPECT_NEAR(c.k1[v], 1 / r, 0.03 / r) << v;
      EXPECT_NEAR(c.k2[v], 0.0, 0.03 / r) << v;
      EXPECT_NEAR(H[v], 0.5 / r, 0.03 * 0.5 / r) << v;
      // d1 follows the circle (perpendicular to the axis), d2 the axis.
      EXPECT_LT(std::fabs(c.d1[v].z()), 0.05) << v;
      EXPECT_GT(std::fabs(c.d2[v].z()), 0.99) << v;
    }
}

struct TorusSample {
  double phi, u;
};

TEST(Curvature, TorusPrincipalCurvaturesAndDerivatives) {
  const double R = 1.0, r = 0.25;
  const int nu = 256, nv = 64;
  Mesh m = test::torus(R, r, nu, nv);
  Curvature c = curvature_of(m);
  ASSERT_EQ(c.dcurv.size(), m.positions.size());
  double max_ds = 0, max_err_c = 0, max_other = 0;
  for (int i = 0; i < nu; ++i)
    for (int j = 0; j < nv; ++j) {
      const int v = i * nv + j;
      const double u = 2 * M_PI * i / nu, phi = 2 * M_PI * j / nv;
      const double k2 = std::cos(phi) / (R + r * std::cos(phi));
      EXPECT_NEAR(c.k1[v], 1 / r, 0.03 / r) << v;
      EXPECT_NEAR(c.k2[v], k2, 0.03 * std::max(std::fabs(k2), 0.2)) << v;
      // d1 is the tube direction φ̂; the analytic ∂k2/∂s along it, s = rφ.
      const Vec3 phi_hat(-std::sin(phi) * std::cos(u), -std::sin(phi) * std::sin(u), std::cos(phi));
      const double sign = c.d1[v].dot(phi_hat) >= 0 ? 1.0 : -1.0;
      EXPECT_GT(std::fabs(c.d1[v].dot(phi_hat)), 0.99);
      const double ds = -R * std::sin(phi) / (r * std::pow(R + r * std::cos(phi), 2));
      max_ds = std::max(max_ds, std::fabs(ds));
      max_err_c = std::max(max_err_c, std::fabs(sign * c.dcurv[v][2] - ds));
      for (int k : {0, 1, 3}) max_other = std::max(max_other, std::fabs(c.dcurv[v][k]));
    }
  EXPECT_LT(max_err_c, 0.03 * max_ds) << "max |∂k2/∂s| = " << max_ds;
  EXPECT_LT(max_other, 0.03 * max_ds);
}

TEST(Curvature, ScaleInvariance) {
  Mesh m = test::torus(1.0, 0.3, 80, 30);
  Curvature ref = curvature_of(m);
  double kmax = 0, dmax = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    kmax = std::max({kmax, std::fabs(ref.k1[v]), std::fabs(ref.k2[v])});
    for (double d : ref.dcurv[v]) dmax = std::max(dmax, std::fabs(d));
  }
  for (double s : {1e-6, 1e6}) {
    Mesh ms = m;
    for (Vec3& p : ms.positions) p *= s;
    Curvature c = curvature_of(ms);
    for (int v = 0; v < m.num_vertices(); ++v) {
      EXPECT_NEAR(c.k1[v] * s, ref.k1[v], 1e-9 * kmax) << s << " " << v;
      EXPECT_NEAR(c.k2[v] * s, ref.k2[v], 1e-9 * kmax) << s << " " << v;
      // Directions are only defined up to sign (and the derivative tensor flips with them).
      const double sign = c.d1[v].dot(ref.d1[v]) >= 0 ? 1.0 : -1.0;
      for (int k = 0; k < 4; ++k) EXPECT_NEAR(sign * c.dcurv[v][k] * s * s, ref.dcurv[v][k], 1e-9 * dmax) << s << " " << v;
    }
  }
}

TEST(Curvature, NeverNaNOnDegenerateInput) {
  // A grid patch plus: a zero-area (collinear) triangle, a triangle with a repeated index,
  // coincident vertices, an isolated vertex and a non-manifold fin on an interior edge.
  Mesh m = test::height_field(6, 6, 1.0, 1.0, [](double x, double y) { return 0.3 * x * x - 0.2 * y * y; });
  const int base = m.num_vertices();
  std::vector<Vec3> p = m.positions;
  std::vector<Tri> t = m.triangles;
  p.push_back({2, 0, 0});
  p.push_back({3, 0, 0});
  p.push_back({4, 0, 0});             // base..base+2 collinear
  p.push_back({9, 9, 9});             // base+3 isolated
  p.push_back({0.5, 0.5, 1});         // base+4 fin apex
  p.push_back(p[0]);                  // base+5 coincides with vertex 0
  t.push_back({base, base + 1, base + 2});
  t.push_back({base + 1, base + 1, base + 2});
  t.push_back({8, 9, base + 4});      // third triangle on an interior edge: non-manifold
  t.push_back({0, base + 5, 1});      // zero-length edge
  Mesh d = Mesh::from_triangles(p, t);
  Topology topo = build_topology(d);
  Curvature c = principal_curvatures(d, topo, vertex_normals(d, topo));
  for (int v = 0; v < d.num_vertices(); ++v) {
    EXPECT_TRUE(std::isfinite(c.k1[v]) && std::isfinite(c.k2[v])) << v;
    EXPECT_TRUE(c.d1[v].allFinite() && c.d2[v].allFinite()) << v;
    for (double x : c.dcurv[v]) EXPECT_TRUE(std::isfinite(x)) << v;
  }
  for (int v : {base, base + 2, base + 3}) {
    EXPECT_EQ(c.k1[v], 0.0) << v;
    EXPECT_EQ(c.k2[v], 0.0) << v;
  }
  for (double x : c.dcurv[base + 3]) EXPECT_EQ(x, 0.0);
}

TEST(Curvature, RejectsBadNormals) {
  Mesh m = test::icosphere(1);
  Topology t = build_topology(m);
  std::vector<Vec3> n(m.num_vertices() - 1, Vec3(0, 0, 1));
  EXPECT_THROW(principal_curvatures(m, t, n), InputError);
  n.assign(m.num_vertices(), Vec3(0, 0, 1));
  n[3] = Vec3(NAN, 0, 0);
  EXPECT_THROW(principal_curvatures(m, t, n), InputError);
}

}  // namespace
}  // namespace polychrome
