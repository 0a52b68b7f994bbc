#include "polychrome/field/penalties.h"

#include <cmath>

#include <Eigen/Geometry>

#include "grooved_plate.h"
#include "polychrome/error.h"
#include "polychrome/field/feature_line_field.h"
#include "polychrome/field/valleys.h"
#include "polychrome/geometry/edge_lengths.h"
#include "polychrome/geometry/normals.h"
#include "test_support.h"

namespace polychrome {
namespace {

/// One edge (0, 1) of length 1 along x, in a triangle; returns its penalty for F0, F1.
double two_vertex_penalty(const Vec3& f0, const Vec3& f1, double eps = 0.25) {
  Mesh m = Mesh::from_triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  Topology t = build_topology(m);
  std::vector<Vec3> f = {f0, f1, Vec3(0, 0, 1)};
  return edge_penalties(m, t, f, eps)[t.find_edge(0, 1)];
}

TEST(Penalties, HandSolvedCases) {
  const Vec3 x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
  EXPECT_NEAR(two_vertex_penalty(-x, x), 1.0, 1e-15);                 // apart: θ = 180°
  EXPECT_EQ(two_vertex_penalty(x, -x), 0.0);                          // toward each other
  EXPECT_EQ(two_vertex_penalty(z, z), 0.0);                           // parallel
  EXPECT_EQ(two_vertex_penalty(y, y), 0.0);
  EXPECT_NEAR(two_vertex_penalty(-x, z), std::sin(M_PI / 4), 1e-15);  // 90°, diverging
  EXPECT_EQ(two_vertex_penalty(x, z), 0.0);                           // 90°, converging
  EXPECT_EQ(two_vertex_penalty(Vec3::Zero(), x), 0.0);                // undefined field
  // Diverging sideways: δ > 0 from the ε² term alone (d·Δ = 0).
  EXPECT_NEAR(two_vertex_penalty(y, -y), 1.0, 1e-15);
  // Eq. 6 literally, for a random pair.
  const Vec3 a = Vec3(0.3, -0.8, 0.2).normalized(), b = Vec3(-0.5, 0.1, 0.9).normalized();
  const double eps = 0.25;
  const Vec3 vi(0, 0, 0), vj(1, 0, 0);
  const double delta = ((vi + eps * a) - (vj + eps * b)).norm() - (vi - vj).norm();
  const double theta = std::acos(a.dot(b));
  EXPECT_NEAR(two_vertex_penalty(a, b, eps), delta > 0 ? std::sin(theta / 2) : 0.0, 1e-12);
  EXPECT_NEAR(two_vertex_penalty(b, a, eps), ((vi + eps * b) - (vj + eps * a)).norm() - 1.0 > 0 ? std::sin(theta / 2) : 0.0, 1e-12);
}

TEST(Penalties, GroovedPlate) {
  auto g = test::grooved_plate(80);
  Topology t = build_topology(g.mesh);
  Curvature c = principal_curvatures(g.mesh, t, vertex_normals(g.mesh, t));
  FeatureLineField F = feature_line_field(g.mesh, t, valley_triangles(g.mesh, t, c, median_edge_length(g.mesh, t)));
  auto P = edge_penalties(g.mesh, t, F.field, 0.5 * min_edge_length(g.mesh, t));
  ASSERT_EQ(P.size(), t.edges.size());
  int crossing = 0, crossing_penalized = 0, far = 0, far_zero = 0;
  for (int e = 0; e < t.num_edges(); ++e) {
    EXPECT_GE(P[e], 0.0);
    EXPECT_LE(P[e], 1.0);
    const double xa = g.clean[t.edges[e][0]].x() - g.x0, xb = g.clean[t.edges[e][1]].x() - g.x0;
    if (xa * xb < 0) {
      ++crossing;
      crossing_penalized += P[e] > 0.3;
    } else if (std::min(std::fabs(xa), std::fabs(xb)) > 3 * g.h()) {
      ++far;
      far_zero += P[e] == 0.0;
    }
  }
  EXPECT_GT(crossing, 150);
  EXPECT_EQ(crossing_penalized, crossing);
  EXPECT_GT(double(far_zero) / far, 0.99);
}

TEST(Penalties, RejectsBadInput) {
  Mesh m = test::strip(2);
  Topology t = build_topology(m);
  std::vector<Vec3> f(m.num_vertices(), Vec3(0, 0, 1));
  EXPECT_THROW(edge_penalties(m, t, f, 0.0), InputError);
  EXPECT_THROW(edge_penalties(m, t, std::vector<Vec3>(2), 0.1), InputError);
  f[1] = Vec3(0, 0, 2);
  EXPECT_THROW(edge_penalties(m, t, f, 0.1), InputError);
}

}  // namespace
}  // namespace polychrome
