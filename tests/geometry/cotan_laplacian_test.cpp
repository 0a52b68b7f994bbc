#include "polychrome/geometry/cotan_laplacian.h"

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "polychrome/error.h"
#include "test_support.h"

namespace polychrome {
namespace {

TEST(CotanLaplacian, RowsSumToZeroAndSymmetric) {
  for (const Mesh& m : {test::icosphere(3), test::torus(1, 0.4, 30, 11), test::cylinder(1, 1, 20, 5)}) {
    Topology t = build_topology(m);
    Eigen::SparseMatrix<double> L = cotan_laplacian(m, t);
    ASSERT_EQ(L.rows(), m.num_vertices());
    Eigen::VectorXd ones = Eigen::VectorXd::Ones(L.cols());
    EXPECT_LT((L * ones).cwiseAbs().maxCoeff(), 1e-10);
    Eigen::SparseMatrix<double> Lt = L.transpose();
    EXPECT_LT((L - Lt).norm(), 1e-12);
    // Positive semi-definite on a random vector (P1 stiffness matrix).
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    Eigen::VectorXd x(L.cols());
    for (int i = 0; i < x.size(); ++i) x[i] = g(rng);
    EXPECT_GE(x.dot(L * x), 0.0);
  }
}

TEST(CotanLaplacian, AnnihilatesLinearFunctionsOnAPlanarGrid) {
  // A jittered planar grid: Σ_j w_ij (p_i − p_j) = 0 at interior vertices for any triangulation.
  Mesh m = test::height_field(12, 9, 2.0, 1.5, [](double, double) { return 0.0; });
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jit(-0.03, 0.03);
  for (int j = 1; j < 9; ++j)
    for (int i = 1; i < 12; ++i) m.positions[j * 13 + i] += Vec3(jit(rng), jit(rng), 0);
  Topology t = build_topology(m);
  Eigen::SparseMatrix<double> L = cotan_laplacian(m, t);
  Eigen::VectorXd f(m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) f[v] = 3 * m.positions[v].x() - 2 * m.positions[v].y() + 1;
  Eigen::VectorXd Lf = L * f;
  for (int j = 1; j < 9; ++j)
    for (int i = 1; i < 12; ++i) EXPECT_NEAR(Lf[j * 13 + i], 0.0, 1e-12);
}

TEST(CotanLaplacian, EquilateralWeights) {
  // Two equilateral triangles sharing edge (0,1): w_01 = 2 cot 60°, boundary edges cot 60°.
  const double h = std::sqrt(3.0) / 2;
  Mesh m = Mesh::from_triangles({{0, 0, 0}, {1, 0, 0}, {0.5, h, 0}, {0.5, -h, 0}}, {{0, 1, 2}, {1, 0, 3}});
  Topology t = build_topology(m);
  auto w = cotan_weights(m, t);
  const double c60 = 1 / std::sqrt(3.0);
  EXPECT_NEAR(w[t.find_edge(0, 1)], 2 * c60, 1e-14);
  EXPECT_NEAR(w[t.find_edge(0, 2)], c60, 1e-14);
  Eigen::SparseMatrix<double> L = cotan_laplacian(m, t);
  EXPECT_NEAR(L.coeff(0, 0), 4 * c60, 1e-14);
  EXPECT_NEAR(L.coeff(0, 1), -2 * c60, 1e-14);
  EXPECT_EQ(L.coeff(2, 3), 0.0);
}

TEST(CotanLaplacian, ClampNegativeAndDegenerate) {
  // A non-Delaunay edge (0,1): opposite angles both ≈ 127°, w < 0 unless clamped.
  Mesh m = Mesh::from_triangles({{0, 0, 0}, {1, 0, 0}, {0.5, 0.1667, 0}, {0.5, -0.1667, 0}, {3, 0, 0}, {4, 0, 0}, {5, 0, 0}},
                                {{0, 1, 2}, {1, 0, 3}, {4, 5, 6}});
  Topology t = build_topology(m);
  EXPECT_LT(cotan_weights(m, t)[t.find_edge(0, 1)], 0.0);
  CotanOptions o;
  o.clamp_negative = true;
  auto w = cotan_weights(m, t, o);
  for (double x : w) {
    EXPECT_GE(x, 0.0);
    EXPECT_TRUE(std::isfinite(x));
  }
  EXPECT_EQ(w[t.find_edge(4, 5)], 0.0);  // zero-area triangle skipped
  Eigen::SparseMatrix<double> L = cotan_laplacian(m, t, o);
  for (int k = 0; k < L.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(L, k); it; ++it) EXPECT_TRUE(std::isfinite(it.value()));
}

}  // namespace
}  // namespace polychrome
