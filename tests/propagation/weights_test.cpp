#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "polychrome/error.h"
#include "polychrome/propagation/weights.h"
#include "test_support.h"

using namespace polychrome;

namespace {

std::vector<double> random_similarity(size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> s(n);
  for (double& x : s) x = u(rng);
  return s;
}

}  // namespace

TEST(LiteralWeights, RowsSumToOneAndFavourTheMostSimilar) {
  Mesh m = test::icosphere(2);
  Topology t = build_topology(m);
  auto s = random_similarity(t.edges.size(), 1);
  auto k = literal_weights(t, s);
  for (int v = 0; v < m.num_vertices(); ++v) {
    double sum = 0, best_s = -1, best_k = -1, kmax = 0;
    for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r) {
      sum += k[r];
      EXPECT_GT(k[r], 0);
      kmax = std::max(kmax, k[r]);
      if (s[t.ring_edge[r]] > best_s) best_s = s[t.ring_edge[r]], best_k = k[r];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
    EXPECT_EQ(best_k, kmax);  // exp(s²/2σ²) increases with s
  }
}

TEST(LiteralWeights, MatchesEq4OnOneRing) {
  // Vertex 0 of a single triangle fan: s = (0.5, 1.0) to its two neighbours.
  Mesh m = Mesh::from_triangles({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
  Topology t = build_topology(m);
  std::vector<double> s(t.edges.size());
  for (size_t e = 0; e < s.size(); ++e) s[e] = t.edges[e] == std::array<int, 2>{0, 1} ? 0.5 : t.edges[e] == std::array<int, 2>{0, 2} ? 1.0 : 0.7;
  auto k = literal_weights(t, s);
  const double sigma = 0.25;  // population std of {0.5, 1.0}
  const double a = std::exp(0.25 / (2 * sigma * sigma)), b = std::exp(1.0 / (2 * sigma * sigma));
  // ring of 0 is {1, 2} (sorted)
  EXPECT_NEAR(k[t.ring_offset[0]], a / (a + b), 1e-12);
  EXPECT_NEAR(k[t.ring_offset[0] + 1], b / (a + b), 1e-12);
}

TEST(LiteralWeights, NoOverflowAndUniformWhenAlike) {
  Mesh m = test::strip(3);
  Topology t = build_topology(m);
  std::vector<double> s(t.edges.size(), 0.95);
  auto k = literal_weights(t, s);
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r) EXPECT_DOUBLE_EQ(k[r], 1.0 / t.degree(v));
  // σ ≈ 1e-4: exponents of ~5e7 would overflow without the max-subtraction.
  for (size_t e = 0; e < s.size(); ++e) s[e] = 1.0 - 1e-4 * double(e % 3);
  k = literal_weights(t, s);
  for (double x : k) EXPECT_TRUE(std::isfinite(x));
  // A σ floor softens the contrast.
  auto soft = literal_weights(t, s, 0.2);
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int r = t.ring_offset[v]; r < t.ring_offset[v + 1]; ++r) EXPECT_NEAR(soft[r], 1.0 / t.degree(v), 0.01);
}

TEST(GlobalWeights, FormulaAndScale) {
  // 1 − s = {0, 0.1, 0.2, 0.3, 0.4}: median 0.2, c = 3 · 0.2 = 0.6.
  std::vector<double> s = {1.0, 0.9, 0.8, 0.7, 0.6};
  auto w = global_weights(s, {}, 3.0, 0.0);
  for (size_t e = 0; e < s.size(); ++e) EXPECT_NEAR(w[e], std::exp(-std::pow((1 - s[e]) / 0.6, 2)), 1e-12);
  // Scale from another similarity (the unpenalized one).
  auto w2 = global_weights(s, {1.0, 1.0, 0.9, 0.9, 0.9}, 1.0, 0.0);  // median(1 − s') = 0.1
  EXPECT_NEAR(w2[4], std::exp(-16.0), 1e-15);
  // Floor.
  auto w3 = global_weights({0.0, 1.0, 1.0}, {}, 0.01, 1e-6);
  EXPECT_EQ(w3[0], 1e-6);
}

TEST(GlobalWeights, MedianZeroGuard) {
  // Most edges have s = 1 (flat faces): median(1 − s) = 0 would make every other weight 0.
  std::vector<double> s(100, 1.0);
  s[3] = 0.5, s[7] = 0.9, s[9] = 0.7;  // positive 1 − s: {0.5, 0.1, 0.3}, median 0.3
  auto w = global_weights(s, {}, 1.0, 0.0);
  EXPECT_EQ(w[0], 1.0);
  EXPECT_NEAR(w[7], std::exp(-std::pow(0.1 / 0.3, 2)), 1e-12);
  EXPECT_GT(w[3], 0.0);
  // Every s = 1: uniform.
  auto u = global_weights(std::vector<double>(10, 1.0), {}, 3.0, 1e-12);
  for (double x : u) EXPECT_EQ(x, 1.0);
}

TEST(PropagationWeights, ModesAndGeometricFactor) {
  Mesh m = test::icosphere(1);
  Topology t = build_topology(m);
  auto s = random_similarity(t.edges.size(), 4);
  WeightOptions o;
  o.mode = WeightMode::Literal;
  auto lit = propagation_weights(t, s, o);
  EXPECT_FALSE(lit.symmetric);
  EXPECT_EQ(lit.ring.size(), t.ring_vertex.size());
  o.mode = WeightMode::Global;
  auto glob = propagation_weights(t, s, o);
  EXPECT_TRUE(glob.symmetric);
  ASSERT_EQ(glob.edge.size(), t.edges.size());
  std::vector<double> g(t.edges.size(), 2.0);
  g[0] = 4.0;
  auto geo = propagation_weights(t, s, o, {}, g);  // normalized to median 1: ×1 except edge 0 ×2, squared
  EXPECT_EQ(o.geometric_power, 2.0);
  EXPECT_NEAR(geo.edge[0], std::max(4 * glob.edge[0], o.min_weight), 1e-15);
  EXPECT_NEAR(geo.edge[1], glob.edge[1], 1e-15);
  o.geometric_power = 1.0;
  auto geo1 = propagation_weights(t, s, o, {}, g);
  EXPECT_NEAR(geo1.edge[0], std::max(2 * glob.edge[0], o.min_weight), 1e-15);
  o.geometric_power = 0.0;
  EXPECT_THROW(propagation_weights(t, s, o, {}, g), InputError);
  o.geometric_power = 2.0;
  EXPECT_THROW(propagation_weights(t, std::vector<double>(3, 1.0), o), InputError);
  s[2] = std::nan("");
  EXPECT_THROW(propagation_weights(t, s, o), InputError);
}
