#include <cmath>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/propagation/label_margin.h"
#include "test_support.h"

using namespace polychrome;

namespace {

/// Two labels on a strip of n quads with P_1(x) = f(x) (P_0 = 1 − f) at every vertex.
LabelProbabilities strip_probabilities(const Mesh& m, double (*f)(double)) {
  LabelProbabilities lp;
  lp.num_labels = 2;
  lp.colored.assign(m.num_vertices(), 1);
  for (const Vec3& p : m.positions) {
    lp.p.push_back(1 - f(p.x()));
    lp.p.push_back(f(p.x()));
  }
  return lp;
}

}  // namespace

TEST(LabelMargin, StripWithTwoStrokesIsLeastSureInTheMiddle) {
  // Strokes at both ends of a strip of 20 quads, uniform weights: the propagated values ramp
  // from one label to the other, so the margin is smallest at x = 10 and the uncertain region
  // (margin < 0.2, i.e. P_1 within 0.4..0.6, about x in 8..12) is one band around the middle.
  const int n = 20;
  Mesh m = test::strip(n);
  Topology t = build_topology(m);
  PropagationWeights w;
  w.edge.assign(t.edges.size(), 1.0);
  LabelPropagator prop(t, m.num_vertices(), w);
  auto id = [&](int i, int j) { return j * (n + 1) + i; };
  LabelProbabilities lp = prop.solve({id(0, 0), id(0, 1), id(n, 0), id(n, 1)}, {0, 0, 1, 1}, 2);
  LabelMargin lm = label_margin(m, t, lp);
  ASSERT_EQ(lm.margin.size(), size_t(m.num_vertices()));
  EXPECT_NEAR(lm.margin[id(0, 0)], 1.0, 1e-12);  // on a stroke
  for (int j = 0; j < 2; ++j)
    for (int i = 0; i < n / 2; ++i) {
      EXPECT_GT(lm.margin[id(i, j)], lm.margin[id(i + 1, j)]) << i;              // falls toward the middle
      EXPECT_GT(lm.margin[id(n - i, j)], lm.margin[id(n - i - 1, j)]) << n - i;  // from both sides
    }
  EXPECT_LT(lm.margin[id(n / 2, 0)], 0.1);
  ASSERT_EQ(lm.regions.size(), 1u);
  const UncertainRegion& r = lm.regions[0];
  EXPECT_TRUE(std::binary_search(r.vertices.begin(), r.vertices.end(), id(n / 2, 0)));
  EXPECT_TRUE(std::binary_search(r.vertices.begin(), r.vertices.end(), id(n / 2, 1)));
  EXPECT_FALSE(std::binary_search(r.vertices.begin(), r.vertices.end(), id(5, 0)));
  EXPECT_NEAR(r.center.x(), 10.0, 1.0);
  EXPECT_GT(r.radius, 1.0);
  EXPECT_LT(r.radius, 3.5);
  EXPECT_LT(r.min_margin, 0.1);
}

TEST(LabelMargin, RegionsComeLargestFirstWithTheirCentres) {
  // P_1 = 0.5 (margin 0) on x in [2, 3] and on x in [10, 14], far from 0.5 elsewhere: two
  // regions, the five-quad band first (area 4 + ...), centred at x = 12, then the one at 2.5.
  Mesh m = test::strip(20);
  Topology t = build_topology(m);
  LabelProbabilities lp = strip_probabilities(m, [](double x) {
    return (x >= 2 && x <= 3) || (x >= 10 && x <= 14) ? 0.5 : x < 8 ? 0.0 : 1.0;
  });
  LabelMargin lm = label_margin(m, t, lp);
  ASSERT_EQ(lm.regions.size(), 2u);
  EXPECT_GT(lm.regions[0].area, lm.regions[1].area);
  EXPECT_NEAR(lm.regions[0].center.x(), 12.0, 1e-9);
  EXPECT_EQ(lm.regions[0].vertices.size(), 10u);  // x = 10..14, both rows
  EXPECT_NEAR(lm.regions[1].center.x(), 2.5, 0.5 + 1e-9);
  EXPECT_EQ(lm.regions[1].vertices.size(), 4u);
  EXPECT_NEAR(lm.regions[0].min_margin, 0.0, 1e-12);
  MarginOptions one;
  one.max_regions = 1;
  EXPECT_EQ(label_margin(m, t, lp, one).regions.size(), 1u);
}

TEST(LabelMargin, OneLabelIsSureAndUncoloredIsUndefined) {
  Mesh m = test::strip(4);
  Topology t = build_topology(m);
  LabelProbabilities lp;
  lp.num_labels = 1;
  lp.colored.assign(m.num_vertices(), 1);
  lp.p.assign(m.num_vertices(), 1.0);
  lp.colored[3] = 0;
  lp.p[3] = 0;
  LabelMargin lm = label_margin(m, t, lp);
  EXPECT_TRUE(std::isnan(lm.margin[3]));
  EXPECT_EQ(lm.margin[0], 1.0);
  EXPECT_TRUE(lm.regions.empty());
}

TEST(LabelMargin, SizeMismatchIsAnInputError) {
  Mesh m = test::strip(4);
  Topology t = build_topology(m);
  LabelProbabilities lp;
  lp.num_labels = 2;
  lp.colored.assign(m.num_vertices(), 1);
  lp.p.assign(3, 0.5);
  EXPECT_THROW(label_margin(m, t, lp), InputError);
}
