#include "polychrome/geometry/edge_lengths.h"

#include <cmath>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "test_support.h"

namespace polychrome {
namespace {

TEST(EdgeLengths, StripMedianAndMin) {
  // strip(n): unit quads split by diagonals: n+1 vertical, 2n horizontal (length 1), n diagonals (√2).
  Mesh m = test::strip(4);
  Topology t = build_topology(m);
  auto len = edge_lengths(m, t);
  ASSERT_EQ(len.size(), 4u + 1 + 8 + 4);
  EXPECT_DOUBLE_EQ(median_edge_length(m, t), 1.0);
  EXPECT_DOUBLE_EQ(min_edge_length(m, t), 1.0);
}

TEST(EdgeLengths, EvenCountAveragesTheMiddle) {
  // A single triangle has 3 edges (odd); two triangles sharing an edge, 5 edges. Build 4 edges:
  // a triangle plus a dangling second triangle sharing nothing gives 6 edges.
  std::vector<Vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {10, 0, 0}, {13, 0, 0}, {10, 4, 0}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}, {3, 4, 5}});
  Topology t = build_topology(m);
  // lengths: 1, 2, √5, 3, 4, 5 → median (√5 + 3)/2.
  EXPECT_NEAR(median_edge_length(m, t), 0.5 * (std::sqrt(5.0) + 3.0), 1e-14);
  EXPECT_DOUBLE_EQ(min_edge_length(m, t), 1.0);
}

TEST(EdgeLengths, ZeroLengthEdgesIgnoredByMin) {
  std::vector<Vec3> p = {{0, 0, 0}, {0, 0, 0}, {0, 0.5, 0}};
  Mesh m = Mesh::from_triangles(p, {{0, 1, 2}});
  Topology t = build_topology(m);
  EXPECT_DOUBLE_EQ(min_edge_length(m, t), 0.5);
  Mesh empty;
  Topology te = build_topology(empty);
  EXPECT_EQ(median_edge_length(empty, te), 0.0);
  EXPECT_EQ(min_edge_length(empty, te), 0.0);
}

}  // namespace
}  // namespace polychrome
