// Valleys that stop color only between strokes of different colors (valley_gates.h), end to end
// through the Colorizer on a flat plate with two hand-drawn feature lines (valleys to Eq. 8 that
// leave the descriptors alone, so that the first solve's border is the plain one, halfway).
#include <cmath>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/valley_gates.h"
#include "test_support.h"

using namespace polychrome;

namespace {

constexpr double kW = 10, kH = 2, kInside = 2.5, kBetween = 5.0;

/// A flat 10 × 2 plate (cells of 0.05).
Mesh plate() { return test::height_field(200, 40, kW, kH, [](double, double) { return 0.0; }); }

/// The same plate with two V-grooves across it (depth 0.25, half-width 0.25) at x = 2.5 and x = 5.
Mesh groove_plate() {
  return test::height_field(200, 40, kW, kH, [](double x, double) {
    return -0.25 * (std::max(0.0, 1.0 - std::abs(x - kInside) / 0.25) + std::max(0.0, 1.0 - std::abs(x - kBetween) / 0.25));
  });
}

/// Feature lines across the plate at x = 2.5 and x = 5: the triangles within 0.05 of either line.
std::vector<int> two_lines(const Mesh& m) {
  std::vector<int> t;
  for (int i = 0; i < m.num_triangles(); ++i) {
    const double x = (m.positions[m.triangles[i][0]].x() + m.positions[m.triangles[i][1]].x() +
                      m.positions[m.triangles[i][2]].x()) / 3;
    if (std::abs(x - kInside) < 0.05 || std::abs(x - kBetween) < 0.05) t.push_back(i);
  }
  return t;
}


Stroke line_stroke(const std::string& hex, const Vec3& rgb, double x) {
  Stroke s;
  s.color = hex;
  s.rgb = rgb;
  for (int k = 0; k <= 10; ++k) {
    ScribblePoint p;
    p.kind = ScribblePoint::Kind::Position;
    p.position = Vec3(x, 0.1 + 1.8 * k / 10.0, 0.5);
    s.points.push_back(p);
  }
  return s;
}

Scribbles red_left_blue_right() {
  Scribbles s;
  s.strokes.push_back(line_stroke("#ff0000", Vec3(1, 0, 0), 0.5));
  s.strokes.push_back(line_stroke("#0000ff", Vec3(0, 0, 1), 9.5));
  return s;
}

double face_x(const Mesh& m, int f) {
  double x = 0;
  for (int q = m.face_offsets[f]; q < m.face_offsets[f + 1]; ++q) x += m.positions[m.face_vertices[q]].x();
  return x / m.face_size(f);
}

/// The share of the faces with x in [lo, hi] labeled `label`.
double share(const Mesh& m, const Coloring& c, double lo, double hi, int label) {
  int n = 0, hit = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    const double x = face_x(m, f);
    if (x < lo || x > hi) continue;
    ++n;
    hit += c.face_labels[f] == label;
  }
  return n ? double(hit) / n : 0.0;
}

}  // namespace

TEST(ValleyGates, ZonesSplitTheMeshBetweenTheValleyComponents) {
  const Mesh m = plate();
  Colorizer c(m, ColorizerOptions{});
  c.set_feature_triangles(two_lines(m));
  const ValleyZones z = valley_zones(m, c.topology(), c.valley_triangles());
  ASSERT_EQ(z.num_components, 2);
  // Each vertex belongs to the groove nearer to it (in x: the plate is flat between them).
  const int left = z.vertex_component[0];
  for (int v = 0; v < m.num_vertices(); ++v) {
    const double x = m.positions[v].x();
    if (std::abs(x - 0.5 * (kInside + kBetween)) < 0.3) continue;  // the Voronoi border, in the flat middle
    EXPECT_EQ(z.vertex_component[v] == left, x < 0.5 * (kInside + kBetween)) << v << " at x " << x;
  }
  // A zone with one label is relaxed; with two labels (more than min_foreign of its area) kept.
  std::vector<int> labels(m.num_vertices(), 0);
  ValleyGateOptions g;
  g.radius = 1.0;
  EXPECT_EQ(kept_valley_components(z, labels, {}, g), (std::vector<char>{0, 0}));
  for (int v = 0; v < m.num_vertices(); ++v) labels[v] = m.positions[v].x() > kBetween + 0.1;
  const std::vector<char> kept = kept_valley_components(z, labels, {}, g);
  EXPECT_EQ(kept[left], 0);
  EXPECT_EQ(kept[1 - left], 1);
  const std::vector<double> f = valley_gate_factors(z, kept, g);
  for (int e = 0; e < c.topology().num_edges(); ++e) EXPECT_EQ(f[e], z.edge_component[e] == left ? 0.0 : 1.0);
  EXPECT_THROW(kept_valley_components(z, std::vector<int>(3, 0), {}, g), InputError);
  EXPECT_THROW(valley_zones(m, c.topology(), std::vector<char>(5, 0)), InputError);
}

TEST(ValleyGates, AValleyInsideOneStrokesRegionLetsItsColorThroughOneBetweenStrokesStillStopsIt) {
  // Red strokes at x = 0.5, blue at x = 9.5, grooves at x = 2.5 and x = 5. Without penalties the
  // grooves' descriptors already stop red at the first groove: the first solve's border is there,
  // and the groove at x = 5 lies inside blue's region. Eq. 8 makes the strip between the grooves a
  // closed pocket that red, nearer, wins; gated, the groove inside blue's region is relaxed, blue
  // crosses it, and the groove between the strokes still stops red.
  const Mesh m = groove_plate();
  ColorizerOptions eq8, gated, basic;
  // A plate: valleys only. The minima rule would lower the weights across both grooves whether
  // or not a gate relaxes the valley penalty there; this test is about the gates.
  for (ColorizerOptions* o : {&eq8, &gated, &basic}) o->shape_diameter.strength = 0, o->minima.strength = 0;
  gated.valley_gates.enabled = true;
  basic.method = Method::Basic;
  Colorizer plain(m, eq8), gates(m, gated), first(m, basic);
  const Coloring a = plain.colorize(red_left_blue_right());
  const Coloring b = gates.colorize(red_left_blue_right());
  const Coloring f = first.colorize(red_left_blue_right());
  EXPECT_GT(share(m, f, 0, kInside - 0.3, 0), 0.99);
  EXPECT_GT(share(m, f, kInside + 0.3, kW, 1), 0.99) << "the first solve's border should be the first groove";
  const double eq8_red = share(m, a, kInside + 0.3, kBetween - 0.3, 0);
  std::printf("red in the pocket between the grooves: Eq. 8 %.3f, gated %.3f\n", eq8_red,
              share(m, b, kInside + 0.3, kBetween - 0.3, 0));
  EXPECT_GT(eq8_red, 0.5) << "Eq. 8 should give the pocket to red (else the test has no teeth)";
  EXPECT_GT(share(m, b, 0, kInside - 0.3, 0), 0.99);
  EXPECT_GT(share(m, b, kInside + 0.3, kW, 1), 0.99);
  // A later solve with the same strokes gives the same labels (the gates are kept, not toggled).
  EXPECT_EQ(gates.colorize(red_left_blue_right()).face_labels, b.face_labels);
  // The limits: every component relaxed is the basic method's weights, every one kept is Eq. 8.
  ColorizerOptions none = gated, all = gated;
  none.valley_gates.min_foreign = 1.0;
  none.valley_gates.min_margin = 0.0;
  all.valley_gates.min_foreign = 0.0;
  Colorizer relax_all(m, none), keep_all(m, all);
  EXPECT_EQ(keep_all.colorize(red_left_blue_right()).face_labels, a.face_labels);
  const std::vector<int> relaxed = relax_all.colorize(red_left_blue_right()).face_labels;
  int differ = 0;
  for (int k = 0; k < m.num_faces(); ++k) differ += relaxed[k] != f.face_labels[k];
  EXPECT_LE(differ, m.num_faces() / 200) << "every valley relaxed: the basic method's labels";
}
