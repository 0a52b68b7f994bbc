// The minima rule's term on a trough z = (x − 1)² (concave seen from its +z normals): k_min is negative
// everywhere and most negative on the line x = 1, so only vertices on that line are minima, and
// only edges at the line get a factor below 1.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/geometry/curvature.h"
#include "polychrome/geometry/normals.h"
#include "polychrome/propagation/minima_rule.h"
#include "test_support.h"

using namespace polychrome;

TEST(MinimaRule, MarksTheTroughsBottomLineOnly) {
  const Mesh m = test::height_field(40, 40, 2.0, 2.0, [](double x, double) { return (x - 1) * (x - 1); });
  const Topology t = build_topology(m);
  const Curvature c = principal_curvatures(m, t, vertex_normals(m, t), CurvatureOptions{.derivatives = false});
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  for (const Vec3& p : m.positions)
    xmin = std::min(xmin, p.x()), xmax = std::max(xmax, p.x()), ymin = std::min(ymin, p.y()), ymax = std::max(ymax, p.y());
  const double cell = (xmax - xmin) / 40, mid = 0.5 * (xmin + xmax);
  const std::vector<double> minima = negative_minima(m, t, c);
  int on_line = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.positions[v];
    const bool border = p.y() <= ymin + 1e-9 || p.y() >= ymax - 1e-9 || p.x() <= xmin + 1e-9 || p.x() >= xmax - 1e-9;
    if (border) continue;  // the one-sided fit at the boundary
    if (std::abs(p.x() - mid) > 1.5 * cell) {
      EXPECT_EQ(minima[v], 0.0) << "x " << p.x();
    } else if (minima[v] > 0) {
      ++on_line;
    }
  }
  EXPECT_GT(on_line, 30);  // the interior of the line (39 interior vertices)

  MinimaOptions o;
  o.strength = 1;
  const std::vector<double> f = minima_factors(m, t, c, o);
  for (size_t e = 0; e < f.size(); ++e) {
    const Vec3& a = m.positions[t.edges[e][0]];
    const Vec3& b = m.positions[t.edges[e][1]];
    if (std::abs(a.x() - mid) > 1.5 * cell && std::abs(b.x() - mid) > 1.5 * cell && a.x() > xmin + 1e-9 &&
        b.x() > xmin + 1e-9 && a.x() < xmax - 1e-9 && b.x() < xmax - 1e-9) {
      EXPECT_EQ(f[e], 1.0);
    }
  }
  EXPECT_LT(*std::min_element(f.begin(), f.end()), 0.7);
  o.strength = 0;
  for (double x : minima_factors(m, t, c, o)) EXPECT_EQ(x, 1.0);
  o.strength = -1;
  EXPECT_THROW(minima_factors(m, t, c, o), InputError);
}

// The direction-aware factor (MinimaOptions::across) on the same trough: its bottom line x = 1 runs
// along y, k_min's direction is x. With across = 1 the edges along the line (both ends on it) keep
// their weight, while with across = 0 they are the weakest of the mesh (both ends minima); the edges
// that cross the line (from it along x) are weakened the same either way.
TEST(MinimaRule, AcrossWeakensEdgesAcrossTheLineOfMinimaNotAlongIt) {
  const int n = 40;
  const Mesh m = test::height_field(n, n, 2.0, 2.0, [](double x, double) { return (x - 1) * (x - 1); });
  const Topology t = build_topology(m);
  const Curvature c = principal_curvatures(m, t, vertex_normals(m, t), CurvatureOptions{.derivatives = false});
  const double cell = 2.0 / n;
  MinimaOptions o;
  o.strength = 1;
  o.across = 0;
  const std::vector<double> plain = minima_factors(m, t, c, o);
  o.across = 1;
  const std::vector<double> directed = minima_factors(m, t, c, o);
  auto on_line = [](const Vec3& p) { return std::abs(p.x() - 1) < 1e-9 && p.y() > 0.1 && p.y() < 1.9; };
  int along = 0, across = 0;
  for (size_t e = 0; e < t.edges.size(); ++e) {
    const Vec3& a = m.positions[t.edges[e][0]];
    const Vec3& b = m.positions[t.edges[e][1]];
    if (on_line(a) && on_line(b)) {  // along the bottom line
      ++along;
      EXPECT_GT(directed[e], 0.95) << "y " << a.y();
      EXPECT_LT(plain[e], 0.45) << "y " << a.y();
    } else if ((on_line(a) || on_line(b)) && std::abs(a.y() - b.y()) < 1e-9 && std::abs(std::abs(a.x() - b.x()) - cell) < 1e-9) {
      ++across;  // from the line along x, across it
      EXPECT_LT(directed[e], 0.7);
      EXPECT_NEAR(directed[e], plain[e], 0.02);
    }
  }
  EXPECT_GT(along, 30);
  EXPECT_GT(across, 60);
  o.across = 1.5;
  EXPECT_THROW(minima_factors(m, t, c, o), InputError);
  o.across = -0.1;
  EXPECT_THROW(minima_factors(m, t, c, o), InputError);
}
