#include <gtest/gtest.h>

#include "polychrome/descriptors/edge_similarity.h"
#include "polychrome/error.h"
#include "test_support.h"

using namespace polychrome;

TEST(EdgeSimilarity, Eq2ScalesByTheLargestDistance) {
  auto s = edge_similarity({0.0, 1.0, 4.0, 2.0});
  ASSERT_EQ(s.size(), 4u);
  EXPECT_DOUBLE_EQ(s[0], 1.0);
  EXPECT_DOUBLE_EQ(s[1], 0.75);
  EXPECT_DOUBLE_EQ(s[2], 0.0);
  EXPECT_DOUBLE_EQ(s[3], 0.5);
}

TEST(EdgeSimilarity, AllEqualDescriptorsGiveOne) {
  auto s = edge_similarity({0.0, 0.0, 0.0});
  for (double x : s) EXPECT_EQ(x, 1.0);
  EXPECT_TRUE(edge_similarity({}).empty());
}

TEST(EdgeSimilarity, RejectsBadDistances) {
  EXPECT_THROW(edge_similarity({1.0, -1.0}), InputError);
  EXPECT_THROW(edge_similarity({std::nan("")}), InputError);
}

TEST(EdgeSimilarity, DistancesFollowTheEdges) {
  Mesh m = test::strip(2);  // 6 vertices
  Topology t = build_topology(m);
  std::vector<DiffusionPyramid> p(m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) p[v].fill(0.0f), p[v][0] = float(v);
  auto D = edge_diffusion_distances(t, p);
  ASSERT_EQ(D.size(), t.edges.size());
  for (size_t e = 0; e < D.size(); ++e) EXPECT_DOUBLE_EQ(D[e], std::abs(t.edges[e][0] - t.edges[e][1]));
  p.pop_back();
  EXPECT_THROW(edge_diffusion_distances(t, p), InputError);
}
