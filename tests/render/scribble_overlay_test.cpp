// Scribbles painted into vertex colors for pictures.
#include <cmath>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "scribble_overlay.h"
#include "test_support.h"

using namespace polychrome;

namespace {

ScribblePoint at(double x, double y) {
  ScribblePoint p;
  p.kind = ScribblePoint::Kind::Position;
  p.position = Vec3(x, y, 0);
  return p;
}

Stroke stroke(const Vec3& rgb, std::vector<ScribblePoint> points) {
  Stroke s;
  s.rgb = rgb;
  s.points = std::move(points);
  return s;
}

}  // namespace

TEST(ScribbleOverlay, PaintsABandAlongTheStrokeOnly) {
  Mesh m = test::height_field(40, 8, 10, 2, [](double, double) { return 0.0; });  // cells 0.25 wide
  Scribbles s;
  s.strokes.push_back(stroke(Vec3(1, 0, 0), {at(5, 0.2), at(5, 1.8)}));
  OverlayOptions o;
  o.width = 0.2 / bounding_box_diagonal(m);  // 0.2 in world units
  const Vec3 gray(0.5, 0.5, 0.5);
  std::vector<Vec3> c = paint_scribbles(m, s, std::vector<Vec3>(m.num_vertices(), gray), o);
  int painted = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.positions[v];
    const double d = std::abs(p.x() - 5);
    if (d < 1e-9 && p.y() > 0.3 && p.y() < 1.7) {
      EXPECT_EQ(c[v], Vec3(1, 0, 0)) << v;
    }
    // seeds lie at most one cell (0.25) from the line, the band adds at most 0.2
    if (d > 0.46) {
      EXPECT_EQ(c[v], gray) << v;
    }
    painted += c[v] != gray;
  }
  EXPECT_GE(painted, 7);
}

TEST(ScribbleOverlay, LaterStrokesPaintOverEarlierOnesAndFeatureLinesAreBlack) {
  Mesh m = test::height_field(40, 8, 10, 2, [](double, double) { return 0.0; });
  Scribbles s;
  s.strokes.push_back(stroke(Vec3(1, 0, 0), {at(1, 1), at(9, 1)}));
  s.strokes.push_back(stroke(Vec3(0, 0, 1), {at(5, 0.2), at(5, 1.8)}));
  FeatureLine f;
  f.points = {at(8, 0.2), at(8, 1.8)};
  s.feature_lines.push_back(f);
  OverlayOptions o;
  o.width = 0.01;
  std::vector<Vec3> c = paint_scribbles(m, s, std::vector<Vec3>(m.num_vertices(), Vec3(1, 1, 1)), o);
  const int crossing = 4 * 41 + 20, on_red = 4 * 41 + 8, on_line = 4 * 41 + 32;  // (5,1), (2,1), (8,1)
  EXPECT_EQ(m.positions[crossing], Vec3(5, 1, 0));
  EXPECT_EQ(c[crossing], Vec3(0, 0, 1));
  EXPECT_EQ(c[on_red], Vec3(1, 0, 0));
  EXPECT_EQ(c[on_line], Vec3(0, 0, 0));
  EXPECT_EQ(c[0], Vec3(1, 1, 1));
}

TEST(ScribbleOverlay, RejectsMismatchedColorsAndBadIds) {
  Mesh m = test::strip(3);
  Scribbles s;
  EXPECT_THROW(paint_scribbles(m, s, std::vector<Vec3>(3)), InputError);
  ScribblePoint p;
  p.kind = ScribblePoint::Kind::Vertex;
  p.vertex = 99;
  s.strokes.push_back(stroke(Vec3(1, 0, 0), {p}));
  EXPECT_THROW(paint_scribbles(m, s, std::vector<Vec3>(m.num_vertices())), InputError);
  s.strokes.clear();
  EXPECT_EQ(paint_scribbles(m, s, std::vector<Vec3>(m.num_vertices(), Vec3(0.1, 0.2, 0.3)))[0], Vec3(0.1, 0.2, 0.3));
}
