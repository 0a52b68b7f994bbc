// Leave-one-out corrections (correction_strokes.h) on a flat strip with uniform weights, where
// the propagated probabilities are close to linear in x between the strokes (a random walk along
// the strip), so which label the solve without a stroke gives its vertices is known.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "polychrome/error.h"
#include "polychrome/propagation/correction_strokes.h"
#include "polychrome/propagation/label_propagation.h"
#include "test_support.h"

using namespace polychrome;

namespace {

/// A 20 × 2 strip (40 × 4 quads, vertices every 0.5) and its propagator with uniform weights.
struct Strip {
  Mesh mesh = test::height_field(40, 4, 20, 2, [](double, double) { return 0.0; });
  Topology topo = build_topology(mesh);
  PropagationWeights weights = [this] {
    PropagationWeights w;
    w.edge.assign(topo.edges.size(), 1.0);
    return w;
  }();
  /// Constraints: each (x, label) a column of vertices across the strip (one stroke each).
  Constraints columns(const std::vector<std::pair<double, int>>& strokes) const {
    Constraints c;
    for (int v = 0; v < mesh.num_vertices(); ++v)
      for (const auto& [x, label] : strokes)
        if (std::abs(mesh.positions[v].x() - x) < 1e-9) c.vertices.push_back(v), c.labels.push_back(label);
    return c;
  }
  /// The flags' value per vertex at x (−1: no constrained vertex there; 2: mixed).
  int flag_at(const Constraints& c, const std::vector<char>& flags, double x) const {
    int out = -1;
    for (size_t i = 0; i < c.vertices.size(); ++i)
      if (std::abs(mesh.positions[c.vertices[i]].x() - x) < 1e-9) out = out < 0 || out == flags[i] ? flags[i] : 2;
    return out;
  }
};

int num_labels_of(const Constraints& c) {
  int k = 0;
  for (int l : c.labels) k = std::max(k, l + 1);
  return k;
}

}  // namespace

TEST(CorrectionStrokes, APartDrawnInTwoStrokesIsNoCorrectionAStrokeInAnotherLabelsRegionIs) {
  const Strip s;
  LabelPropagator prop(s.topo, s.mesh.num_vertices(), s.weights);
  int calls = 0;
  auto flags_of = [&](const Constraints& c, const CorrectionOptions& o = {}) {
    std::vector<int> ids(num_labels_of(c));
    for (size_t k = 0; k < ids.size(); ++k) ids[k] = static_cast<int>(k);
    const LabelProbabilities lp = prop.solve(c.vertices, c.labels, ids);
    calls = 0;
    return correction_strokes(
        s.topo, c, lp,
        [&](const std::vector<int>& vertices, const std::vector<int>& labels, LabelProbabilities* out) {
          ++calls;
          EXPECT_TRUE(prop.solve_update(vertices, labels, ids, out));  // a stroke removed: an update
          return true;
        },
        o);
  };
  // Label 0 drawn at x = 1 and at x = 4 (one part, two strokes), label 1 at x = 19: without the
  // stroke at 4 its vertices are still 0 (P_0 ≈ 15/18), without the one at 1 too (the walk from
  // x = 1 meets the column at 4 first): neither is a correction.
  const Constraints part = s.columns({{1, 0}, {4, 0}, {19, 1}});
  std::vector<char> f = flags_of(part);
  EXPECT_EQ(s.flag_at(part, f, 1), 0);
  EXPECT_EQ(s.flag_at(part, f, 4), 0);
  EXPECT_EQ(s.flag_at(part, f, 19), 0);
  EXPECT_EQ(calls, 2);  // the two strokes of label 0, not label 1's only one
  // Label 0 drawn again at x = 12, where label 1 leads without it (P_0 ≈ 7/18): a correction,
  // and label 0's region (x < 15.5 with it) stands without it (x < 10: 10/15.5 of it, more than
  // the 0.6 of CorrectionOptions::stands); its first stroke at x = 1 is not (without it the
  // column at 12 still labels x = 1 as 0). Asking the region to keep 0.9 of itself, none is.
  const Constraints fixed = s.columns({{1, 0}, {12, 0}, {19, 1}});
  f = flags_of(fixed);
  EXPECT_EQ(s.flag_at(fixed, f, 1), 0);
  EXPECT_EQ(s.flag_at(fixed, f, 12), 1);
  EXPECT_EQ(s.flag_at(fixed, f, 19), 0);
  CorrectionOptions strict;
  strict.stands = 0.9;
  f = flags_of(fixed, strict);
  EXPECT_EQ(s.flag_at(fixed, f, 12), 0);
  // Label 0 on both ends, label 1 in the middle: each label-0 stroke is its region's only one
  // (a second leg of one color), no correction; without the region condition and with any share
  // of label 0 standing both are (without either, label 1 takes its end).
  const Constraints legs = s.columns({{1, 0}, {10, 1}, {19, 0}});
  f = flags_of(legs);
  EXPECT_EQ(s.flag_at(legs, f, 1), 0);
  EXPECT_EQ(s.flag_at(legs, f, 19), 0);
  EXPECT_EQ(calls, 0);
  CorrectionOptions anywhere;
  anywhere.shared_region = false;
  anywhere.stands = 0;
  f = flags_of(legs, anywhere);
  EXPECT_EQ(s.flag_at(legs, f, 1), 1);
  EXPECT_EQ(s.flag_at(legs, f, 10), 0);
  EXPECT_EQ(s.flag_at(legs, f, 19), 1);
  // One stroke per label: no candidate, no solve.
  const Constraints once = s.columns({{1, 0}, {19, 1}});
  f = flags_of(once, anywhere);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(std::count(f.begin(), f.end(), 1), 0);
  // Mismatched probabilities are an input error.
  LabelProbabilities bad;
  bad.num_labels = 2;
  EXPECT_THROW(correction_strokes(s.topo, once, bad, {}), InputError);
}

TEST(CorrectionStrokes, ASolveUpdateEqualsASolveAndLeavesThePropagatorAsItWas) {
  // LabelPropagator::solve_update of the constraints without a stroke gives a from-scratch
  // solve's probabilities, and the next solve() of the full set is as before (not rebased onto
  // the look, its result still cached, its base the full set's).
  const Strip s;
  const Constraints full = s.columns({{1, 0}, {12, 0}, {19, 1}}), without = s.columns({{1, 0}, {19, 1}});
  LabelPropagator prop(s.topo, s.mesh.num_vertices(), s.weights);
  LabelProbabilities none;
  EXPECT_FALSE(prop.solve_update(without.vertices, without.labels, {0, 1}, &none));  // no factorization yet
  EXPECT_TRUE(none.p.empty());
  const LabelProbabilities first = prop.solve(full.vertices, full.labels, {0, 1});
  LabelProbabilities look;
  ASSERT_TRUE(prop.solve_update(without.vertices, without.labels, {0, 1}, &look));
  LabelPropagator fresh(s.topo, s.mesh.num_vertices(), s.weights);
  const LabelProbabilities want = fresh.solve(without.vertices, without.labels, {0, 1});
  ASSERT_EQ(look.p.size(), want.p.size());
  for (size_t i = 0; i < want.p.size(); ++i) ASSERT_NEAR(look.p[i], want.p[i], 1e-9) << i;
  EXPECT_EQ(look.colored, want.colored);
  const LabelProbabilities again = prop.solve(full.vertices, full.labels, {0, 1});
  EXPECT_EQ(again.changed_rows, 0);  // the cached result: the look did not replace it
  EXPECT_EQ(again.p, first.p);
  // The base is still the full set's factorization: one more column (5 vertices) is a change of
  // 5 rows (10 had the look become the base).
  const Constraints more = s.columns({{1, 0}, {12, 0}, {17, 1}, {19, 1}});
  EXPECT_EQ(prop.solve(more.vertices, more.labels, {0, 1}).changed_rows, 5);
  EXPECT_THROW(prop.solve_update({0}, {2}, {0, 1}, &look), InputError);
}
