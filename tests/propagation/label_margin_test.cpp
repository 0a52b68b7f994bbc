#include <algorithm>
#include <cmath>
#include <set>
#include <utility>
#include <vector>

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

/// Three labels on the unit square, P_k ∝ exp(−|x − s_k| / 0.15) of the distance to a stroke
/// point s_k: A = (0.15, 0.5) on the left, B = (0.85, 0.9) and C = (0.85, 0.1) on the right. The
/// labels' borders are the bisectors: A|B and A|C run from a junction at about (0.5, 0.5) to the
/// top and bottom edges, B|C is the short segment y = 0.5 from the junction to the right edge.
LabelProbabilities three_points(const Mesh& m) {
  const Vec3 s[3] = {{0.15, 0.5, 0}, {0.85, 0.9, 0}, {0.85, 0.1, 0}};
  LabelProbabilities lp;
  lp.num_labels = 3;
  lp.colored.assign(m.num_vertices(), 1);
  for (const Vec3& p : m.positions) {
    double e[3], sum = 0;
    for (int k = 0; k < 3; ++k) sum += e[k] = std::exp(-(p - s[k]).norm() / 0.15);
    for (int k = 0; k < 3; ++k) lp.p.push_back(e[k] / sum);
  }
  return lp;
}

}  // namespace

TEST(LabelMargin, EachRegionIsOneBorderBandAndTheLongestComesFirst) {
  // The three borders' bands meet at the junction: as one connected set of uncertain vertices
  // they are one region (per_label_pair false, the default); per pair of leading labels they are three, each
  // the band of one border, and the first (largest) is A|B or A|C, whose centre lies on its
  // bisector: a stroke there lands on that border.
  Mesh m = test::height_field(40, 40, 1.0, 1.0, [](double, double) { return 0.0; });
  Topology t = build_topology(m);
  const LabelProbabilities lp = three_points(m);
  const LabelMargin one = label_margin(m, t, lp);
  ASSERT_EQ(one.regions.size(), 1u) << "the three bands do not touch: the test could not tell";

  MarginOptions bands;
  bands.per_label_pair = true;
  const LabelMargin lm = label_margin(m, t, lp, bands);
  ASSERT_EQ(lm.regions.size(), 3u);
  auto pair_of = [](int a, int b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  std::set<std::pair<int, int>> pairs;
  size_t total = 0;
  for (const UncertainRegion& r : lm.regions) {
    const std::pair<int, int> pr = pair_of(r.labels[0], r.labels[1]);
    pairs.insert(pr);
    total += r.vertices.size();
    for (int v : r.vertices) {  // every vertex's two leading labels are the region's pair
      std::vector<int> order = {0, 1, 2};
      std::sort(order.begin(), order.end(), [&](int a, int b) { return lp.p[3 * v + a] > lp.p[3 * v + b]; });
      EXPECT_EQ(pair_of(order[0], order[1]), pr) << v;
      EXPECT_LT(lm.margin[v], 0.2);
    }
  }
  EXPECT_EQ(pairs.size(), 3u);
  EXPECT_EQ(total, one.regions[0].vertices.size());  // the same vertices, split by border
  const UncertainRegion& first = lm.regions[0];
  EXPECT_EQ(pair_of(first.labels[0], first.labels[1]).first, 0) << "the short B|C band came first";
  EXPECT_GT(first.area, lm.regions[2].area);
  EXPECT_EQ(pair_of(lm.regions[2].labels[0], lm.regions[2].labels[1]), std::make_pair(1, 2));
  // Its centre: on its border (equidistant from A and its other stroke point), in the band.
  const Vec3 a(0.15, 0.5, 0), other = first.labels[0] == 1 || first.labels[1] == 1 ? Vec3(0.85, 0.9, 0) : Vec3(0.85, 0.1, 0);
  EXPECT_LT(std::abs((first.center - a).norm() - (first.center - other).norm()), 0.06) << first.center.transpose();
  EXPECT_TRUE(std::binary_search(first.vertices.begin(), first.vertices.end(), first.center_vertex));
}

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
