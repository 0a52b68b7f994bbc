#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <utility>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/geometry/curvature.h"
#include "polychrome/geometry/normals.h"
#include "polychrome/propagation/concavity_weights.h"
#include "polychrome/propagation/label_refinement.h"
#include "polychrome/propagation/colorizer.h"
#include "polychrome/propagation/minima_rule.h"
#include "test_support.h"

using namespace polychrome;

namespace {

/// A 10 × 2 plate (20 × 4 cells) folded along x = x0 with slope ±0.5: a valley (concave, seen from
/// the +z side the normals face) for sign > 0, a ridge for sign < 0.
Mesh folded_plate(double x0, double sign) {
  return test::height_field(20, 4, 10, 2, [=](double x, double) { return sign * 0.5 * std::abs(x - x0); });
}

/// P_1 = x / 10, P_0 = 1 − P_1 at every vertex: the propagated border at x = 5.
LabelProbabilities ramp(const Mesh& m) {
  LabelProbabilities lp;
  lp.num_labels = 2;
  lp.colored.assign(m.num_vertices(), 1);
  for (const Vec3& p : m.positions) lp.p.push_back(1 - p.x() / 10), lp.p.push_back(p.x() / 10);
  return lp;
}

std::vector<int> argmax_faces(const Mesh& m, const LabelProbabilities& lp) {
  std::vector<int> out(m.num_faces());
  for (int f = 0; f < m.num_faces(); ++f) {
    double a = 0, b = 0;
    for (int q = m.face_offsets[f]; q < m.face_offsets[f + 1]; ++q) a += lp.p[2 * m.face_vertices[q]], b += lp.p[2 * m.face_vertices[q] + 1];
    out[f] = b > a ? 1 : 0;
  }
  return out;
}

double face_x(const Mesh& m, int f) {
  double x = 0;
  for (int q = m.face_offsets[f]; q < m.face_offsets[f + 1]; ++q) x += m.positions[m.face_vertices[q]].x();
  return x / m.face_size(f);
}

}  // namespace

TEST(Concavity, FoldEdgesGetLaisDistanceFlatOnesZero) {
  // Normals (∓0.5, 0, 1)/√1.25 on either side of the fold: 1 − cos θ = 1 − 0.75/1.25 = 0.4; a
  // valley is concave (η = 1), a ridge convex (η = 0.2).
  for (double sign : {1.0, -1.0}) {
    Mesh m = folded_plate(5, sign);
    Topology t = build_topology(m);
    const std::vector<double> d = concavity_distances(m, t);
    int fold = 0;
    for (size_t e = 0; e < t.edges.size(); ++e) {
      const Vec3 a = m.positions[t.edges[e][0]], b = m.positions[t.edges[e][1]];
      if (std::abs(a.x() - 5) < 1e-9 && std::abs(b.x() - 5) < 1e-9 && t.edge_triangle_offset[e + 1] - t.edge_triangle_offset[e] == 2) {
        EXPECT_NEAR(d[e], sign > 0 ? 0.4 : 0.08, 1e-12) << e;
        ++fold;
      } else {
        EXPECT_NEAR(d[e], 0.0, 1e-12) << e;
      }
    }
    EXPECT_EQ(fold, 4);  // the four grid edges along x = 5, one per cell row
  }
  ConcavityOptions off;
  Mesh m = folded_plate(5, 1);
  Topology t = build_topology(m);
  for (double f : concavity_factors(m, t, off)) EXPECT_EQ(f, 1.0);
  ConcavityOptions on;
  on.strength = 2;
  const std::vector<double> f = concavity_factors(m, t, on);
  EXPECT_LT(*std::min_element(f.begin(), f.end()), 0.01);
  EXPECT_EQ(*std::max_element(f.begin(), f.end()), 1.0);
}

TEST(MinimumCut, CutsTheBottleneck) {
  // s=0 → 1 (5), 1 → 2 (1), 2 → t=3 (5), and a parallel path 0 → 2 (0.5): the cut {0, 1} | {2, 3}
  // (value 1.5) is the unique minimum.
  const std::vector<char> side = minimum_cut(4, {{0, 1}, {1, 2}, {2, 3}, {0, 2}}, {5, 1, 5, 0.5}, 0, 3);
  EXPECT_EQ(side, (std::vector<char>{1, 1, 0, 0}));
  const std::vector<char> other = minimum_cut(4, {{0, 1}, {1, 2}, {2, 3}}, {1, 5, 5}, 0, 3);
  EXPECT_EQ(other, (std::vector<char>{1, 0, 0, 0}));
  EXPECT_THROW(minimum_cut(2, {{0, 5}}, {1}, 0, 1), InputError);
}

TEST(LabelRefinement, BorderSnapsToTheConcaveCreaseInsideTheFuzzyBand) {
  // The propagation puts the border at x = 5; a valley runs across the plate at x = 6, inside
  // the fuzzy band (|P_1 − P_0| < 0.5: x in 2.5..7.5). The cut follows the crease: faces left
  // of x = 6 take label 0, right of it label 1.
  Mesh m = folded_plate(6, 1);
  Topology t = build_topology(m);
  LabelProbabilities lp = ramp(m);
  std::vector<int> before = argmax_faces(m, lp);
  RefinementOptions o;
  o.enabled = true;
  o.band = 0.5;
  o.data = 0;
  o.reach = 0;  // the margin alone bounds the band
  std::vector<int> after = refine_face_labels(m, t, lp, before, o);
  for (int f = 0; f < m.num_faces(); ++f) {
    EXPECT_EQ(before[f], face_x(m, f) > 5 ? 1 : 0) << f;
    EXPECT_EQ(after[f], face_x(m, f) > 6 ? 1 : 0) << f << " at x " << face_x(m, f);
  }
  // Bounded to 0.1 × sqrt(20) ≈ 0.45 of the propagated border, the band does not reach the
  // crease 1 away: the border stays.
  o.reach = 0.1;
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o), before);
  o.reach = 0.3;  // ≈ 1.34: it does
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o), after);
  o.reach = 0;
  // A strong data term keeps the propagation's border; disabled, nothing changes.
  o.data = 100;
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o), before);
  o.enabled = false;
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o), before);
  // A ridge (convex) at x = 6 is not a border: with no crease cost the flat cut stays where
  // the propagation leans (every cut across the plate has the same length; the data term decides).
  Mesh r = folded_plate(6, -1);
  Topology rt = build_topology(r);
  LabelProbabilities rlp = ramp(r);
  o.enabled = true;
  o.data = 0.2;
  o.crease.convex_eta = 0;
  std::vector<int> rb = argmax_faces(r, rlp);
  EXPECT_EQ(refine_face_labels(r, rt, rlp, rb, o), rb);
}

TEST(LabelRefinement, SizeMismatchIsAnInputError) {
  Mesh m = test::strip(4);
  Topology t = build_topology(m);
  LabelProbabilities lp = ramp(m);
  RefinementOptions o;
  o.enabled = true;
  EXPECT_THROW(refine_face_labels(m, t, lp, std::vector<int>(3, 0), o), InputError);
}

namespace {

/// Face labels of a sphere colored from two single-point strokes at antipodes, with the cut.
std::vector<int> dot_strokes_on_a_sphere(const Mesh& m, double reach) {
  ColorizerOptions o;
  o.refinement.enabled = true;
  o.refinement.reach = reach;
  o.shape_diameter.strength = 0;  // the sphere's SDF is constant: its factor would be ray noise alone
  Colorizer c(m, o);
  int far = 0;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (m.positions[v].dot(m.positions[0]) < m.positions[far].dot(m.positions[0])) far = v;
  Scribbles s;
  for (auto [hex, v] : {std::pair{"#ff0000", 0}, std::pair{"#0000ff", far}}) {
    Stroke st;
    st.color = hex;
    st.rgb = hex[1] == 'f' ? Vec3(1, 0, 0) : Vec3(0, 0, 1);
    ScribblePoint p;
    p.vertex = v;
    st.points.push_back(p);
    s.strokes.push_back(st);
  }
  return c.colorize(s).face_labels;
}

}  // namespace

TEST(LabelRefinement, DotStrokesOnASphereKeepTheirHalves) {
  // One point of each color at antipodes of a sphere: the propagation splits it at the great
  // circle halfway. Margins are small almost everywhere, so the margin alone puts most of the
  // sphere in the band; the bounded band lets the cut move the border by at most its reach.
  const Mesh m = test::icosphere(4);
  const Vec3 a = m.positions[0].normalized();
  auto side_of = [&](int f) {
    Vec3 c = Vec3::Zero();
    for (int q = m.face_offsets[f]; q < m.face_offsets[f + 1]; ++q) c += m.positions[m.face_vertices[q]];
    return c.normalized().dot(a);
  };
  auto smaller_share = [&](const std::vector<int>& labels) {
    int red = 0;
    for (int l : labels) red += l == 0;
    return double(std::min(red, int(labels.size()) - red)) / labels.size();
  };
  const std::vector<int> bounded = dot_strokes_on_a_sphere(m, RefinementOptions{}.reach);
  const std::vector<int> unbounded = dot_strokes_on_a_sphere(m, 0);
  std::printf("smaller label's share of the faces: bounded %.3f, unbounded %.3f\n", smaller_share(bounded),
              smaller_share(unbounded));
  EXPECT_LT(smaller_share(unbounded), 0.4) << "the unbounded cut should shrink a label (else the test has no teeth)";
  // The bound: no face farther than reach × sqrt(4π) (plus a face) from the great circle halfway
  // (the propagated border) changes side.
  const double reach = RefinementOptions{}.reach * std::sqrt(4 * M_PI) + 0.1;
  int far = 0;
  for (int f = 0; f < m.num_faces(); ++f)
    if (std::abs(std::asin(std::clamp(side_of(f), -1.0, 1.0))) > reach) {
      EXPECT_EQ(bounded[f], side_of(f) > 0 ? 0 : 1) << f;
      ++far;
    }
  EXPECT_GT(far, m.num_faces() / 2);
}

TEST(LabelRefinement, PartCuesInTheCutCostsMoveTheBorderToAShallowGroove) {
  // A 10 × 2 plate (40 × 8 cells) with a shallow groove z = −0.05 exp(−((x − 6)/0.5)²) across it:
  // its bottom line x = 6 holds the negative minima of k_min, but its dihedral angles are tiny,
  // so with the crease term off every cut across the plate costs about the same and the data term
  // keeps the propagation's border at x = 5. The minima rule's factors (strength 3) in the cut's
  // costs make the groove the cheap place to cut: faces left of x = 6 take label 0, right label 1.
  const Mesh m = test::height_field(40, 8, 10, 2, [](double x, double) { return -0.05 * std::exp(-std::pow((x - 6) / 0.5, 2)); });
  const Topology t = build_topology(m);
  const LabelProbabilities lp = ramp(m);
  const std::vector<int> before = argmax_faces(m, lp);
  RefinementOptions o;
  o.crease.strength = 0;  // the cut's own concavity term off: only the part cue differs
  o.reach = 0;            // the margin alone bounds the band (x in 2.5..7.5)
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o), before);
  MinimaOptions mo;
  mo.strength = 3;
  mo.across = 0;  // as the cut's factors (colorizer.cpp): the edges along the groove are the ones cut
  const std::vector<double> f = minima_factors(m, t, principal_curvatures(m, t, vertex_normals(m, t), CurvatureOptions{.derivatives = false}), mo);
  const std::vector<int> after = refine_face_labels(m, t, lp, before, o, f);
  // The border follows the groove to within its cells (0.25 wide): the triangles of the column
  // just left of x = 6 may go either way (the data term leans them to label 1).
  int moved = 0;
  for (int g = 0; g < m.num_faces(); ++g) {
    if (std::abs(face_x(m, g) - 6) > 0.25) {
      EXPECT_EQ(after[g], face_x(m, g) > 6 ? 1 : 0) << g << " at x " << face_x(m, g);
    }
    moved += after[g] != before[g];
  }
  // Of the 4 columns of cells between x = 5 and 6 (16 triangles each), at least 3 move.
  EXPECT_GE(moved, 3 * 16);
  EXPECT_LE(moved, 4 * 16);
  // The factors must have one value per edge.
  EXPECT_THROW(refine_face_labels(m, t, lp, before, o, std::vector<double>(3, 1.0)), InputError);
}

TEST(LabelRefinement, TheColorizerHandsTheCutItsPartCuesOnlyWhenAsked) {
  const Mesh m = test::height_field(40, 8, 10, 2, [](double x, double) { return -0.05 * std::exp(-std::pow((x - 6) / 0.5, 2)); });
  ColorizerOptions o;
  EXPECT_TRUE(Colorizer(m, o).cut_factors().empty());  // off by default
  o.refinement.minima = 3;
  const Colorizer c(m, o);
  const std::vector<double>& f = c.cut_factors();
  ASSERT_EQ(f.size(), c.topology().edges.size());
  // Low at the groove's bottom line, about 1 far from it (flat: k_min is 0 up to rounding).
  for (size_t e = 0; e < f.size(); ++e) {
    const double x = 0.5 * (m.positions[c.topology().edges[e][0]].x() + m.positions[c.topology().edges[e][1]].x());
    if (std::abs(x - 6) > 1.0) {
      EXPECT_GT(f[e], 0.99) << "x " << x;
    }
  }
  EXPECT_LT(*std::min_element(f.begin(), f.end()), 0.2);
}

TEST(LabelRefinement, TheStrokeGuardKeepsFacesNearAStrokeOfTheirLabel) {
  // The crease plate of BorderSnapsToTheConcaveCreaseInsideTheFuzzyBand: the propagation's
  // border at x = 5, a valley at x = 6; without the guard the cut moves the border to the valley
  // (faces in 5..6 become label 0). A stroke of label 1 along the vertex column x = 5.5 (inside
  // that strip) guards the faces around it: with a guard of 0.05 × sqrt(20) ≈ 0.22 (less than a
  // cell, 0.5) the faces touching x = 5.5 (all of 5..6) are sure label 1 and the border does not move
  // toward the stroke.
  Mesh m = folded_plate(6, 1);
  Topology t = build_topology(m);
  LabelProbabilities lp = ramp(m);
  const std::vector<int> before = argmax_faces(m, lp);
  RefinementOptions o;  // the default data term: flat cuts across the plate all cost the same
  o.reach = 0;
  Constraints strokes;
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (std::abs(m.positions[v].x() - 5.5) < 1e-9) strokes.vertices.push_back(v), strokes.labels.push_back(1);
    if (std::abs(m.positions[v].x() - 1.0) < 1e-9) strokes.vertices.push_back(v), strokes.labels.push_back(0);
  }
  const std::vector<int> cut = refine_face_labels(m, t, lp, before, o, {}, &strokes);  // the guard off (0)
  for (int f = 0; f < m.num_faces(); ++f) EXPECT_EQ(cut[f], face_x(m, f) > 6 ? 1 : 0) << f;
  o.stroke_guard = 0.05;
  const std::vector<int> guarded = refine_face_labels(m, t, lp, before, o, {}, &strokes);
  for (int f = 0; f < m.num_faces(); ++f)  // (left of 5, where cuts tie, the border may move away from the stroke)
    if (face_x(m, f) > 5) {
      EXPECT_EQ(guarded[f], 1) << f << " at x " << face_x(m, f);
    }
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o), cut);  // no strokes given: no guard
  // A stroke only guards faces of its own label: label 1's stroke moved into label 0's side
  // (x = 4.5) guards nothing there, and the cut moves the border to the valley again.
  Constraints inside;
  for (int v = 0; v < m.num_vertices(); ++v)
    if (std::abs(m.positions[v].x() - 4.5) < 1e-9) inside.vertices.push_back(v), inside.labels.push_back(1);
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o, {}, &inside), cut);
  // Constraints out of range are an input error.
  Constraints bad;
  bad.vertices = {m.num_vertices()};
  bad.labels = {0};
  EXPECT_THROW(refine_face_labels(m, t, lp, before, o, {}, &bad), InputError);
  bad.vertices = {0};
  bad.labels = {2};
  EXPECT_THROW(refine_face_labels(m, t, lp, before, o, {}, &bad), InputError);
}

TEST(LabelRefinement, ACorrectedLabelKeepsItsPropagatedBorder) {
  // The crease plate again: propagated border at x = 5, a valley at x = 6; the cut moves the
  // border to the valley (faces in 5..6 become label 0). Label 1 drawn twice (columns x = 7.5 and
  // x = 9.5, four grid edges apart: two strokes) is a corrected label: with keep_corrected_pairs
  // the pair (0, 1) keeps the propagated border. Drawn once (one column, or two columns one or
  // two edges apart, which join into one stroke), the cut moves it as before.
  Mesh m = folded_plate(6, 1);
  Topology t = build_topology(m);
  LabelProbabilities lp = ramp(m);
  const std::vector<int> before = argmax_faces(m, lp);
  RefinementOptions o;
  o.reach = 0;
  auto columns = [&](std::vector<double> xs1) {
    Constraints c;
    for (int v = 0; v < m.num_vertices(); ++v) {
      const double x = m.positions[v].x();
      if (std::abs(x - 1.0) < 1e-9) c.vertices.push_back(v), c.labels.push_back(0);
      for (double x1 : xs1)
        if (std::abs(x - x1) < 1e-9) c.vertices.push_back(v), c.labels.push_back(1);
    }
    return c;
  };
  const Constraints once = columns({9.5}), twice = columns({7.5, 9.5});
  o.keep_corrected_pairs = false;
  const std::vector<int> cut = refine_face_labels(m, t, lp, before, o, {}, &twice);
  int moved = 0;
  for (int f = 0; f < m.num_faces(); ++f) {
    EXPECT_EQ(cut[f], face_x(m, f) > 6 ? 1 : 0) << f;
    moved += cut[f] != before[f];
  }
  EXPECT_EQ(moved, 2 * 4 * 2);  // the strip 5..6: two cells per row, four rows, two triangles each
  o.keep_corrected_pairs = true;
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o, {}, &twice), before);
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o, {}, &once), cut);
  const Constraints adjacent = columns({9.0, 9.5}), two_apart = columns({8.5, 9.5});
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o, {}, &adjacent), cut);
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o, {}, &two_apart), cut);
  EXPECT_EQ(refine_face_labels(m, t, lp, before, o), cut);  // no strokes given: the cut as before
}

TEST(LabelRefinement, ACorrectionKeepsItsBorderTheFirstStrokesBorderIsCut) {
  // A 20 × 2 plate with valleys at x = 6 and x = 14; propagated borders at x = 5 (labels 0 | 1)
  // and x = 15 (1 | 2): P_0 = 1 − x/10, P_1 = x/10 left of 10, P_1 = 2 − x/10, P_2 = x/10 − 1
  // right of it. The cut moves both borders into label 1's side, to the valleys. Label 1 drawn
  // first at x = 11, then again at x = 8 (a later stroke in the same region of label 1: a
  // correction). The left band is nearer the correction and keeps the border at x = 5; the right
  // band is nearer the first stroke and is still cut to x = 14. Drawn the other way round (x = 8
  // first), the left border is cut and the right one kept; without the drawing order, or with
  // keep_corrections = cut, both are cut; with `region`, the corrected region keeps both.
  Mesh m = test::height_field(40, 4, 20, 2, [](double x, double) { return 0.5 * std::abs(x - 6) + 0.5 * std::abs(x - 14); });
  Topology t = build_topology(m);
  LabelProbabilities lp;
  lp.num_labels = 3;
  lp.colored.assign(m.num_vertices(), 1);
  for (const Vec3& p : m.positions) {
    const double x = p.x();
    if (x <= 10) lp.p.insert(lp.p.end(), {1 - x / 10, x / 10, 0.0});
    else lp.p.insert(lp.p.end(), {0.0, 2 - x / 10, x / 10 - 1});
  }
  std::vector<int> before(m.num_faces());
  for (int f = 0; f < m.num_faces(); ++f) before[f] = face_x(m, f) < 5 ? 0 : face_x(m, f) < 15 ? 1 : 2;
  RefinementOptions o;
  o.reach = 0;
  auto strokes = [&](std::vector<double> xs) {  // label 0 at x = 1, label 2 at x = 19, label 1 at xs in this order
    Constraints c;
    std::vector<std::array<int, 3>> rows;  // (vertex, label, stroke)
    for (int v = 0; v < m.num_vertices(); ++v) {
      const double x = m.positions[v].x();
      if (std::abs(x - 1) < 1e-9) rows.push_back({v, 0, 0});
      if (std::abs(x - 19) < 1e-9) rows.push_back({v, 2, 1});
      for (size_t i = 0; i < xs.size(); ++i)
        if (std::abs(x - xs[i]) < 1e-9) rows.push_back({v, 1, 2 + static_cast<int>(i)});
    }
    std::sort(rows.begin(), rows.end());
    for (const auto& r : rows) c.vertices.push_back(r[0]), c.labels.push_back(r[1]), c.strokes.push_back(r[2]);
    return c;
  };
  auto expect = [&](const std::vector<int>& got, bool left_kept, bool right_kept) {
    for (int f = 0; f < m.num_faces(); ++f) {
      const double x = face_x(m, f);
      const int want = x < (left_kept ? 5 : 6) ? 0 : x < (right_kept ? 15 : 14) ? 1 : 2;
      EXPECT_EQ(got[f], want) << f << " at x " << x << (left_kept ? " left kept" : " left cut")
                              << (right_kept ? ", right kept" : ", right cut");
    }
  };
  const Constraints corrected = strokes({11, 8}), reversed = strokes({8, 11}), once = strokes({11});
  o.corrections_in_order = true;  // session 9's rule (the drawing order)
  o.keep_corrections = RefinementOptions::Corrections::cut;
  expect(refine_face_labels(m, t, lp, before, o, {}, &corrected), false, false);
  o.keep_corrections = RefinementOptions::Corrections::nearest;
  expect(refine_face_labels(m, t, lp, before, o, {}, &corrected), true, false);
  expect(refine_face_labels(m, t, lp, before, o, {}, &reversed), false, true);
  expect(refine_face_labels(m, t, lp, before, o, {}, &once), false, false);
  Constraints unordered = corrected;
  unordered.strokes.clear();
  expect(refine_face_labels(m, t, lp, before, o, {}, &unordered), false, false);
  expect(refine_face_labels(m, t, lp, before, o), false, false);
  o.keep_corrections = RefinementOptions::Corrections::region;
  expect(refine_face_labels(m, t, lp, before, o, {}, &corrected), true, true);
  expect(refine_face_labels(m, t, lp, before, o, {}, &once), false, false);
  unordered.strokes = {0};  // stroke indices that do not match the vertices are an input error
  EXPECT_THROW(refine_face_labels(m, t, lp, before, o, {}, &unordered), InputError);
  // The corrections given as flags (correction_strokes.h; no drawing order needed): the stroke
  // flagged a correction keeps the borders it holds as the order's correction did.
  o.corrections_in_order = false;
  Constraints plain = corrected;
  plain.strokes.clear();
  auto flagged = [&](double x) {  // the stroke of label 1 at x a correction
    std::vector<char> f(plain.vertices.size(), 0);
    for (size_t i = 0; i < f.size(); ++i) f[i] = plain.labels[i] == 1 && std::abs(m.positions[plain.vertices[i]].x() - x) < 1e-9;
    return f;
  };
  o.keep_corrections = RefinementOptions::Corrections::nearest;
  expect(refine_face_labels(m, t, lp, before, o, {}, &plain, flagged(8)), true, false);
  expect(refine_face_labels(m, t, lp, before, o, {}, &plain, flagged(11)), false, true);
  expect(refine_face_labels(m, t, lp, before, o, {}, &plain, flagged(3)), false, false);  // none flagged
  expect(refine_face_labels(m, t, lp, before, o, {}, &plain), false, false);            // no flags
  expect(refine_face_labels(m, t, lp, before, o, {}, &corrected), false, false);        // order not read
  o.keep_corrections = RefinementOptions::Corrections::region;
  expect(refine_face_labels(m, t, lp, before, o, {}, &plain, flagged(8)), true, true);
  o.keep_corrections = RefinementOptions::Corrections::cut;
  expect(refine_face_labels(m, t, lp, before, o, {}, &plain, flagged(8)), false, false);
  EXPECT_THROW(refine_face_labels(m, t, lp, before, o, {}, &plain, std::vector<char>(3, 0)), InputError);
  EXPECT_THROW(refine_face_labels(m, t, lp, before, o, {}, nullptr, flagged(8)), InputError);
}

TEST(LabelRefinement, ALaterStrokeInARegionOfItsOwnIsNoCorrection) {
  // The plate of the test above with labels 0 | 1 | 0: P_1 = x/10 left of 10, 2 − x/10 right of
  // it, P_0 = 1 − P_1; borders at x = 5 and 15, valleys at 6 and 14 (the cut moves both into
  // label 1's side). Label 0 drawn at x = 1 and later at x = 19, in the other region of label 0
  // (a second leg of the camel, not a correction): both borders are cut. Drawn later at x = 3
  // instead, in the region of its first stroke, it is a correction: the left border is kept.
  Mesh m = test::height_field(40, 4, 20, 2, [](double x, double) { return 0.5 * std::abs(x - 6) + 0.5 * std::abs(x - 14); });
  Topology t = build_topology(m);
  LabelProbabilities lp;
  lp.num_labels = 2;
  lp.colored.assign(m.num_vertices(), 1);
  for (const Vec3& p : m.positions) {
    const double p1 = p.x() <= 10 ? p.x() / 10 : 2 - p.x() / 10;
    lp.p.push_back(1 - p1), lp.p.push_back(p1);
  }
  std::vector<int> before(m.num_faces());
  for (int f = 0; f < m.num_faces(); ++f) before[f] = face_x(m, f) > 5 && face_x(m, f) < 15 ? 1 : 0;
  RefinementOptions o;
  o.reach = 0;
  auto strokes = [&](double x0) {  // label 0 at x = 1 (stroke 0), label 1 at x = 10 (1), label 0 at x0 (2)
    Constraints c;
    for (int v = 0; v < m.num_vertices(); ++v) {
      const double x = m.positions[v].x();
      if (std::abs(x - 1) < 1e-9) c.vertices.push_back(v), c.labels.push_back(0), c.strokes.push_back(0);
      if (std::abs(x - 10) < 1e-9) c.vertices.push_back(v), c.labels.push_back(1), c.strokes.push_back(1);
      if (std::abs(x - x0) < 1e-9) c.vertices.push_back(v), c.labels.push_back(0), c.strokes.push_back(2);
    }
    return c;
  };
  auto expect = [&](const std::vector<int>& got, bool left_kept) {
    for (int f = 0; f < m.num_faces(); ++f) {
      const double x = face_x(m, f);
      EXPECT_EQ(got[f], x > (left_kept ? 5 : 6) && x < 14 ? 1 : 0) << f << " at x " << x;
    }
  };
  const Constraints apart = strokes(19), beside = strokes(3);
  o.corrections_in_order = true;  // session 9's rule (the drawing order)
  for (auto mode : {RefinementOptions::Corrections::nearest, RefinementOptions::Corrections::region}) {
    o.keep_corrections = mode;
    expect(refine_face_labels(m, t, lp, before, o, {}, &apart), false);
    expect(refine_face_labels(m, t, lp, before, o, {}, &beside), true);
  }
}
