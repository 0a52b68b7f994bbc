#include <random>

#include <gtest/gtest.h>

#include "polychrome/multires/probability_transfer.h"
#include "test_support.h"

using namespace polychrome;

TEST(ProbabilityTransfer, KeptVerticesAreIdenticalAndALinearFieldOnAPlaneIsExact) {
  // A wavy-free plane, simplified to 1/8: every input vertex lies on the proxy surface, and a
  // linear function of position interpolates exactly on its triangles.
  const Mesh m = test::height_field(60, 40, 3.0, 2.0, [](double, double) { return 0.0; });
  ProxyOptions o;
  o.target_faces = m.num_triangles() / 8;
  const Proxy p = simplify_to_proxy(m, o);
  ASSERT_LT(p.mesh.num_vertices(), m.num_vertices() / 4);
  const SurfaceLocator loc(p.mesh);
  const TransferMap map = proxy_transfer_map(m, p, loc, 2);
  EXPECT_EQ(map.reassigned, 0);
  const int K = 2;
  auto f = [](const Vec3& x) { return 2.0 * x.x() - 3.0 * x.y() + 1.0; };
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> rows(size_t(p.mesh.num_vertices()) * K);
  for (int q = 0; q < p.mesh.num_vertices(); ++q) {
    rows[size_t(q) * K] = f(p.mesh.positions[q]);
    rows[size_t(q) * K + 1] = u(rng);  // arbitrary: kept vertices must still read it unchanged
  }
  const std::vector<double> out = transfer_rows(map, rows, K);
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_NEAR(out[size_t(v) * K], f(m.positions[v]), 1e-9) << "vertex " << v;
    if (p.proxy_of[v] >= 0) {
      EXPECT_EQ(out[size_t(v) * K + 1], rows[size_t(p.proxy_of[v]) * K + 1]);
    }
  }
}

TEST(ProbabilityTransfer, TransferredProbabilitiesStaySumOneAndConstraintsLandOnTheClosestCorner) {
  const Mesh m = test::icosphere(4);
  ProxyOptions o;
  o.target_faces = 500;
  const Proxy p = simplify_to_proxy(m, o);
  const SurfaceLocator loc(p.mesh);
  const TransferMap map = proxy_transfer_map(m, p, loc, 1);
  LabelProbabilities lp;
  lp.num_labels = 3;
  lp.colored.assign(p.mesh.num_vertices(), 1);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int q = 0; q < p.mesh.num_vertices(); ++q) {
    double a = u(rng), b = u(rng), c = u(rng), s = a + b + c;
    lp.p.insert(lp.p.end(), {a / s, b / s, c / s});
  }
  const LabelProbabilities t = transfer_probabilities(map, lp);
  for (int v = 0; v < m.num_vertices(); ++v) {
    EXPECT_TRUE(t.colored[v]);
    EXPECT_NEAR(t.p[3 * v] + t.p[3 * v + 1] + t.p[3 * v + 2], 1.0, 1e-12);
  }
  // A kept vertex constrains itself; a removed one the proxy corner nearest to it.
  int kept = -1, moved = -1;
  for (int v = 0; v < m.num_vertices() && (kept < 0 || moved < 0); ++v) (p.proxy_of[v] >= 0 ? kept : moved) = v;
  Constraints full;
  full.vertices = {std::min(kept, moved), std::max(kept, moved)};
  full.labels = {kept < moved ? 0 : 1, kept < moved ? 1 : 0};
  full.label_colors = {"#ff0000", "#00ff00"};
  full.label_rgb = {Vec3(1, 0, 0), Vec3(0, 1, 0)};
  const Constraints pc = proxy_constraints(m, p, loc, full);
  ASSERT_EQ(pc.vertices.size(), 2u);
  int nearest = 0;
  for (int q = 1; q < p.mesh.num_vertices(); ++q)
    if ((p.mesh.positions[q] - m.positions[moved]).norm() < (p.mesh.positions[nearest] - m.positions[moved]).norm()) nearest = q;
  for (size_t i = 0; i < 2; ++i) {
    if (pc.vertices[i] == p.proxy_of[kept]) {
      EXPECT_EQ(pc.labels[i], 0);
    } else {
      EXPECT_EQ(pc.vertices[i], nearest);
      EXPECT_EQ(pc.labels[i], 1);
    }
  }
}
