// Section 4 against color bleeding, end to end on generated plates (the paper's Fig. 4 and
// Fig. 9 claims): a groove interrupted by a gap, and a hand-drawn feature line.
#include <cmath>

#include <gtest/gtest.h>

#include "polychrome/propagation/colorizer.h"
#include "test_support.h"

using namespace polychrome;

namespace {

ScribblePoint at(double x, double y, double z = 0.5) {
  ScribblePoint p;
  p.kind = ScribblePoint::Kind::Position;
  p.position = Vec3(x, y, z);
  return p;
}

Stroke line_stroke(const std::string& hex, const Vec3& rgb, double x, double y0, double y1) {
  Stroke s;
  s.color = hex;
  s.rgb = rgb;
  for (int k = 0; k <= 10; ++k) s.points.push_back(at(x, y0 + (y1 - y0) * k / 10.0));
  return s;
}

constexpr double kW = 6, kH = 3, kGapLo = 1.2, kGapHi = 1.8;

/// A 6 × 3 plate with a V-groove along x = 3 (depth 0.25, half-width 0.25), interrupted for
/// y in the gap [1.2, 1.8] where the plate is flat.
Mesh gapped_groove_plate() {
  return test::height_field(120, 60, kW, kH, [](double x, double y) {
    if (y > kGapLo && y < kGapHi) return 0.0;
    return -0.25 * std::max(0.0, 1.0 - std::abs(x - 3.0) / 0.25);
  });
}

Scribbles red_left_blue_right() {
  Scribbles s;
  s.strokes.push_back(line_stroke("#ff0000", Vec3(1, 0, 0), 0.5, 0.2, 2.8));
  s.strokes.push_back(line_stroke("#0000ff", Vec3(0, 0, 1), 5.5, 0.2, 2.8));
  return s;
}

/// Mean share of the wrong color on the far side of the groove, next to the gap: red right of
/// the groove and blue left of it, over the vertices within 0.3–1.2 of the groove in the gap's rows.
double leaked(const Mesh& m, const Coloring& c) {
  double sum = 0;
  int n = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.positions[v];
    if (p.y() < kGapLo || p.y() > kGapHi) continue;
    const double d = p.x() - 3.0;
    if (std::abs(d) < 0.3 || std::abs(d) > 1.2) continue;
    sum += d > 0 ? c.vertex_colors[v].x() : c.vertex_colors[v].z();
    ++n;
  }
  return sum / n;
}

}  // namespace

TEST(Bleeding, FullMethodClosesTheGapInTheGroove) {
  Mesh m = gapped_groove_plate();
  ColorizerOptions basic_opt, full_opt;
  basic_opt.method = Method::Basic;
  full_opt.method = Method::Full;
  Colorizer basic(m, basic_opt), full(m, full_opt);
  const double leak_basic = leaked(m, basic.colorize(red_left_blue_right()));
  const double leak_full = leaked(m, full.colorize(red_left_blue_right()));
  RecordProperty("leak_basic", std::to_string(leak_basic));
  RecordProperty("leak_full", std::to_string(leak_full));
  std::printf("leaked color near the gap: basic %.3f, full %.3f\n", leak_basic, leak_full);
  EXPECT_GT(leak_basic, 0.05) << "the basic method should leak through the gap (else the test has no teeth)";
  EXPECT_LE(leak_full, 0.5 * leak_basic);
  // Far from the gap both methods keep each side its own color.
  Coloring c = full.colorize(red_left_blue_right());
  for (int v = 0; v < m.num_vertices(); ++v) {
    const Vec3& p = m.positions[v];
    if (p.x() < 2.5) {
      EXPECT_GT(c.vertex_colors[v].x(), 0.5) << v;
    }
    if (p.x() > 3.5) {
      EXPECT_GT(c.vertex_colors[v].z(), 0.5) << v;
    }
  }
}

TEST(Bleeding, HandDrawnFeatureLineSplitsAFlatRegion) {
  // A flat plate has no valley: without a feature line the two colors meet half-way (x = 3).
  Mesh m = test::height_field(120, 60, kW, kH, [](double, double) { return 0.0; });
  Scribbles s = red_left_blue_right();
  Colorizer c(m, ColorizerOptions{});
  Coloring without = c.colorize(s);
  // A feature line across the whole plate at x = 2 (the user's Fig. 9 line).
  FeatureLine line;
  for (int k = 0; k <= 30; ++k) line.points.push_back(at(2.0, kH * k / 30.0));
  s.feature_lines.push_back(line);
  Coloring with = c.colorize(s);
  int moved = 0, checked = 0;
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double x = m.positions[v].x();
    if (x > 2.3 && x < 2.8) {
      ++checked;
      EXPECT_EQ(without.vertex_labels[v], 0) << "without the line, x < 3 is red's";
      EXPECT_EQ(with.vertex_labels[v], 1) << "with the line at x = 2, x > 2.3 is blue's (vertex " << v << ")";
      moved += with.vertex_labels[v] == 1;
    }
    if (x < 1.7) {
      EXPECT_EQ(with.vertex_labels[v], 0) << v;
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_EQ(moved, checked);
  // Removing the line restores the first result.
  s.feature_lines.clear();
  Coloring again = c.colorize(s);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(again.vertex_labels[v], without.vertex_labels[v]);
}

TEST(Bleeding, AFeatureLineInTheServersSessionIsRespectedAndExact) {
  // The server's session (approximate answers allowed, as server/session.cpp sets them, the cut
  // off) after strokes and a rebase: a hand-drawn line at x = 2 moves the border there at once,
  // and the answer (after the rebase the idle thread runs, should it be approximate) equals a
  // from-scratch colorization with the line to 1e-9. By default (`colorize`, Python) the answer
  // after a line is exact at once.
  Mesh m = test::height_field(120, 60, kW, kH, [](double, double) { return 0.0; });
  Scribbles s = red_left_blue_right();
  FeatureLine line;
  for (int k = 0; k <= 30; ++k) line.points.push_back(at(2.0, kH * k / 30.0));
  ColorizerOptions server;
  server.refinement.enabled = false;
  server.solver.approximate_large_updates = true;
  ColorizerOptions scratch;
  scratch.prefactor = false;
  scratch.solver.incremental = false;
  Colorizer ref(m, scratch);
  Coloring without = ref.colorize(s);
  Scribbles with_line = s;
  with_line.feature_lines.push_back(line);
  const Coloring want = ref.colorize(with_line);
  auto max_diff = [](const Coloring& x, const Coloring& y) {
    double d = 0;
    for (size_t v = 0; v < x.vertex_colors.size(); ++v)
      d = std::max(d, (x.vertex_colors[v] - y.vertex_colors[v]).cwiseAbs().maxCoeff());
    return d;
  };
  for (const ColorizerOptions& o : {server, ColorizerOptions{}}) {
    const bool is_server = o.solver.approximate_large_updates;
    SCOPED_TRACE(is_server ? "server session" : "defaults");
    Colorizer c(m, o);
    const Constraints k = scribble_constraints(c.mesh(), c.topology(), c.locator(), s);
    c.solve(k);
    c.rebase();
    c.set_feature_triangles(feature_line_triangles(c.mesh(), c.topology(), c.locator(), with_line));
    const Coloring first = c.solve(k);
    if (!is_server) {
      EXPECT_FALSE(first.approximate);
    }
    // The first answer respects the line: between it and the half-way border of the plate
    // without it, blue; left of it, red.
    int checked = 0;
    for (int v = 0; v < m.num_vertices(); ++v) {
      const double x = m.positions[v].x();
      if (x > 2.3 && x < 2.8) {
        ++checked;
        ASSERT_EQ(without.vertex_labels[v], 0) << "without the line, x < 3 is red's";
        EXPECT_EQ(first.vertex_labels[v], 1) << "vertex " << v;
      }
      if (x < 1.7) {
        EXPECT_EQ(first.vertex_labels[v], 0) << "vertex " << v;
      }
    }
    EXPECT_GT(checked, 100);
    if (first.approximate) {
      EXPECT_GT(c.rebase(), 0.0);
      const Coloring exact = c.solve(k);
      EXPECT_FALSE(exact.approximate);
      EXPECT_LT(max_diff(exact, want), 1e-9);
    } else {
      EXPECT_LT(max_diff(first, want), 1e-9);
    }
  }
}
