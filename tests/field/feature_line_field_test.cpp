#include "polychrome/field/feature_line_field.h"

#include <cmath>
#include <numeric>

#include <Eigen/Geometry>

#include "grooved_plate.h"
#include "polychrome/error.h"
#include "polychrome/field/valleys.h"
#include "polychrome/geometry/edge_lengths.h"
#include "polychrome/geometry/normals.h"
#include "test_support.h"

namespace polychrome {
namespace {

/// Valley flags for the triangles whose centroid lies in [x_lo, x_hi].
std::vector<char> band(const Mesh& m, double x_lo, double x_hi) {
  std::vector<char> v(m.num_triangles(), 0);
  for (int t = 0; t < m.num_triangles(); ++t) {
    double x = 0;
    for (int i : m.triangles[t]) x += m.positions[i].x() / 3;
    v[t] = x >= x_lo && x <= x_hi;
  }
  return v;
}

TEST(FeatureLineField, PointsAwayFromTheGrooveOnBothSides) {
  auto g = test::grooved_plate(80);
  Topology t = build_topology(g.mesh);
  Curvature c = principal_curvatures(g.mesh, t, vertex_normals(g.mesh, t));
  auto valleys = valley_triangles(g.mesh, t, c, median_edge_length(g.mesh, t));
  FeatureLineField F = feature_line_field(g.mesh, t, valleys);
  ASSERT_GT(F.fixed_vertices, 0);
  int left = 0, right = 0;
  for (int v = 0; v < g.mesh.num_vertices(); ++v) {
    EXPECT_NEAR(F.field[v].norm(), 1.0, 1e-9) << v;
    const double x = g.clean[v].x();
    if (x < g.x0 - 2 * g.h()) {
      EXPECT_LT(F.field[v].x(), -0.5) << v;
      ++left;
    } else if (x > g.x0 + 2 * g.h()) {
      EXPECT_GT(F.field[v].x(), 0.5) << v;
      ++right;
    }
    EXPECT_NEAR(F.field[v].y(), 0.0, 1e-6) << v;  // perpendicular to the groove
  }
  EXPECT_GT(left, 1000);
  EXPECT_GT(right, 1000);
}

TEST(FeatureLineField, NoisyGrooveStillSplitsTheSides) {
  auto g = test::grooved_plate(100, 0.001, 5);
  Topology t = build_topology(g.mesh);
  Curvature c = principal_curvatures(g.mesh, t, vertex_normals(g.mesh, t));
  FeatureLineField F = feature_line_field(g.mesh, t, valley_triangles(g.mesh, t, c, median_edge_length(g.mesh, t)));
  int ok = 0, n = 0;
  for (int v = 0; v < g.mesh.num_vertices(); ++v) {
    const double dx = g.clean[v].x() - g.x0;
    if (std::fabs(dx) < 0.05) continue;
    ++n;
    ok += F.field[v].x() * dx > 0;
  }
  EXPECT_GT(double(ok) / n, 0.98);
}

TEST(FeatureLineField, SurroundingDirectionsArePerpendicularToTheMarkedEdge) {
  // A strip along x with the faces of its first cell as the valley: the one surrounding face is in
  // the second cell, its marked edge the vertical x = 1, so both x = 1 vertices get +x. The x = 0
  // vertices are marked but on no surrounding face (black): free, they follow the field, +x too.
  Mesh m = test::strip(6);
  Topology t = build_topology(m);
  FeatureLineField F = feature_line_field(m, t, band(m, 0.0, 1.0));
  EXPECT_EQ(F.fixed_vertices, 2);
  EXPECT_EQ(F.black_vertices, 2);
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_EQ(F.boundary[v], std::fabs(m.positions[v].x() - 1.0) < 1e-12) << v;
    EXPECT_NEAR((F.field[v] - Vec3(1, 0, 0)).norm(), 0.0, 1e-9) << v;
  }
}

TEST(FeatureLineField, BlackVerticesAreFreeAndInterpolated) {
  // A valley band three cells wide: the vertices inside it have no direction of their own.
  Mesh m = test::height_field(30, 10, 3.0, 1.0, [](double, double) { return 0.0; });
  Topology t = build_topology(m);
  FeatureLineField F = feature_line_field(m, t, band(m, 1.0, 1.3));
  EXPECT_GT(F.black_vertices, 0);
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double x = m.positions[v].x();
    if (x < 0.95) {
      EXPECT_NEAR(F.field[v].x(), -1.0, 1e-9);
    }
    if (x > 1.35) {
      EXPECT_NEAR(F.field[v].x(), 1.0, 1e-9);
    }
    if (x > 1.05 && x < 1.25) {
      // Free; on a flat plate the harmonic x component runs linearly from −1 to 1 across the band
      // (−1/3 at 1.1, 1/3 at 1.2) and y = z = 0, so the normalized field is ∓x.
      EXPECT_FALSE(F.boundary[v]);
      EXPECT_NEAR(F.field[v].x(), x < 1.15 ? -1.0 : 1.0, 1e-9);
    }
  }
}

TEST(FeatureLineField, ComponentsWithoutValleysGetZero) {
  Mesh a = test::strip(4), b = test::strip(3);
  std::vector<Vec3> p = a.positions;
  std::vector<Tri> tris = a.triangles;
  const int off = a.num_vertices();
  for (const Vec3& q : b.positions) p.push_back(q + Vec3(0, 5, 0));
  for (Tri tri : b.triangles) tris.push_back({tri[0] + off, tri[1] + off, tri[2] + off});
  p.push_back(Vec3(9, 9, 9));  // isolated vertex
  Mesh m = Mesh::from_triangles(p, tris);
  Topology t = build_topology(m);
  std::vector<char> v(m.num_triangles(), 0);
  v[0] = v[1] = 1;  // first cell of the first strip
  FeatureLineField F = feature_line_field(m, t, v);
  for (int i = off; i < m.num_vertices(); ++i) EXPECT_EQ(F.field[i], Vec3::Zero());
  for (int i = 0; i < off; ++i) {
    if (m.positions[i].x() > 0.5) {
      EXPECT_NEAR(F.field[i].norm(), 1.0, 1e-9);
    }
  }
}

TEST(FeatureLineField, NoValleysNoField) {
  Mesh m = test::icosphere(2);
  Topology t = build_topology(m);
  FeatureLineField F = feature_line_field(m, t, std::vector<char>(m.num_triangles(), 0));
  EXPECT_EQ(F.fixed_vertices, 0);
  for (const Vec3& f : F.field) EXPECT_EQ(f, Vec3::Zero());
}

TEST(FeatureLineField, SolverReuseMatchesOneShot) {
  auto g = test::grooved_plate(40);
  Topology t = build_topology(g.mesh);
  FeatureLineFieldSolver solver(g.mesh, t);
  for (auto [lo, hi] : {std::pair{0.2, 0.25}, std::pair{0.5, 0.53}, std::pair{0.7, 0.9}}) {
    auto v = band(g.mesh, lo, hi);
    FeatureLineField a = solver.solve(v), b = feature_line_field(g.mesh, t, v);
    ASSERT_EQ(a.boundary, b.boundary);
    for (int i = 0; i < g.mesh.num_vertices(); ++i) EXPECT_NEAR((a.field[i] - b.field[i]).norm(), 0.0, 1e-9);
  }
}

TEST(FeatureLineField, LineAddedToTheValleysIsAnExactUpdate) {
  // A base valley set, then hand-drawn lines added to it (one crossing the base: some of its fixed
  // vertices are freed, one apart) and removed again: each field from the base's factorization
  // equals a global solve.
  auto g = test::grooved_plate(60);
  Topology t = build_topology(g.mesh);
  FeatureLineFieldSolver solver(g.mesh, t);
  const std::vector<char> base = band(g.mesh, 0.3, 0.33);
  ASSERT_FALSE(solver.solve(base, true).updated);  // no base yet: a factorization
  std::vector<char> crossing = base, apart = base;
  for (int tri = 0; tri < g.mesh.num_triangles(); ++tri) {
    double x = 0, y = 0;
    for (int i : g.mesh.triangles[tri]) x += g.mesh.positions[i].x() / 3, y += g.mesh.positions[i].y() / 3;
    if (std::abs(y - 0.5) < 0.012 && x > 0.2 && x < 0.6) crossing[tri] = 1;
    if (std::abs(x - y) < 0.01 && x > 0.6 && x < 0.9) apart[tri] = 1;
  }
  for (const auto& v : {apart, base, crossing, apart, base}) {
    FeatureLineField a = solver.solve(v, true), b = feature_line_field(g.mesh, t, v);
    EXPECT_TRUE(a.updated);
    ASSERT_EQ(a.boundary, b.boundary);
    double worst = 0;
    for (int i = 0; i < g.mesh.num_vertices(); ++i) worst = std::max(worst, (a.field[i] - b.field[i]).norm());
    EXPECT_LT(worst, 1e-9);
    // A difference the test can see: the line changes the field.
    double changed = 0;
    const FeatureLineField c = feature_line_field(g.mesh, t, base);
    for (int i = 0; i < g.mesh.num_vertices(); ++i) changed = std::max(changed, (a.field[i] - c.field[i]).norm());
    if (v != base) {
      EXPECT_GT(changed, 0.1);
    }
  }
}

TEST(FeatureLineField, GivenOrderingGivesTheSameField) {
  // A fill-reducing order only renumbers the unknowns: reversed and shuffled orders must give the
  // field of CHOLMOD's own ordering, on valleys with black vertices and several fixed sets.
  auto g = test::grooved_plate(40);
  Topology t = build_topology(g.mesh);
  const int nv = g.mesh.num_vertices();
  std::vector<int> reversed(nv), shuffled(nv);
  for (int i = 0; i < nv; ++i) reversed[i] = nv - 1 - i, shuffled[i] = static_cast<int>((7919LL * i) % nv);
  ASSERT_EQ(std::gcd(7919, nv), 1);
  FeatureLineFieldSolver plain(g.mesh, t), rev(g.mesh, t, {}, reversed), shuf(g.mesh, t, {}, shuffled);
  for (auto [lo, hi] : {std::pair{0.2, 0.25}, std::pair{0.45, 0.6}}) {
    auto v = band(g.mesh, lo, hi);
    FeatureLineField a = plain.solve(v), b = rev.solve(v), c = shuf.solve(v);
    ASSERT_GT(a.fixed_vertices, 0);
    EXPECT_EQ(a.boundary, b.boundary);
    EXPECT_EQ(a.boundary, c.boundary);
    for (int i = 0; i < nv; ++i) {
      EXPECT_NEAR((a.field[i] - b.field[i]).norm(), 0.0, 1e-9);
      EXPECT_NEAR((a.field[i] - c.field[i]).norm(), 0.0, 1e-9);
    }
  }
  std::vector<int> bad = reversed;
  bad[0] = bad[1];
  EXPECT_THROW(FeatureLineFieldSolver(g.mesh, t, {}, bad), InputError);
  EXPECT_THROW(FeatureLineFieldSolver(g.mesh, t, {}, std::vector<int>(nv - 1, 0)), InputError);
}

TEST(FeatureLineField, HarmonicAwayFromTheValleys) {
  // Valleys on both ends of a plate: the x component of F is harmonic in between — linear in x on
  // a flat grid, and it must change sign in the middle.
  Mesh m = test::height_field(40, 6, 4.0, 0.6, [](double, double) { return 0.0; });
  Topology t = build_topology(m);
  std::vector<char> v = band(m, 0.0, 0.1), w = band(m, 3.9, 4.0);
  for (size_t i = 0; i < v.size(); ++i) v[i] |= w[i];
  FeatureLineField F = feature_line_field(m, t, v);
  // Inside, F points +x near the left valley and −x near the right one (toward each other).
  double at_1 = 0, at_3 = 0;
  for (int i = 0; i < m.num_vertices(); ++i) {
    if (std::fabs(m.positions[i].x() - 1.0) < 1e-9) at_1 = F.field[i].x();
    if (std::fabs(m.positions[i].x() - 3.0) < 1e-9) at_3 = F.field[i].x();
  }
  EXPECT_GT(at_1, 0.99);
  EXPECT_LT(at_3, -0.99);
}

TEST(FeatureLineField, RejectsBadInput) {
  Mesh m = test::strip(3);
  Topology t = build_topology(m);
  EXPECT_THROW(feature_line_field(m, t, std::vector<char>(2, 0)), InputError);
  FieldOptions o;
  o.min_norm = -1;
  EXPECT_THROW(feature_line_field(m, t, std::vector<char>(m.num_triangles(), 0), o), InputError);
}

}  // namespace
}  // namespace polychrome
