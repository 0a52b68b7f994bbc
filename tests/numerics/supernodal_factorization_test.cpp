// The parallel supernodal factorization against CHOLMOD's on the same analysis: the same factor
// up to rounding, solves that satisfy the system, a non-SPD matrix refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "../../src/numerics/sparse_cholesky.h"
#include "../../src/numerics/supernodal_factorization.h"
#include "polychrome/error.h"

namespace polychrome::numerics {
namespace {

/// A weighted graph Laplacian + shift·I on `copies` disjoint triangulated n × n grids (the
/// pattern of a mesh), as an upper-triangular CSC matrix; `dense` also holds it row by column.
struct Matrix {
  int n = 0;
  std::vector<int> col_start, col_rows;
  std::vector<double> values;
  std::map<std::pair<int, int>, double> entries;  // (row, col), row <= col
};

Matrix grid_laplacian(int side, int copies, double shift, unsigned seed) {
  Matrix m;
  m.n = side * side * copies;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> w(0.1, 1.0);
  auto add = [&](int a, int b, double v) { m.entries[{std::min(a, b), std::max(a, b)}] += v; };
  for (int c = 0; c < copies; ++c)
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const int v = c * side * side + y * side + x;
        add(v, v, shift);
        auto edge = [&](int u) {
          const double e = w(rng);
          add(v, u, -e), add(v, v, e), add(u, u, e);
        };
        if (x + 1 < side) edge(v + 1);
        if (y + 1 < side) edge(v + side);
        if (x + 1 < side && y + 1 < side) edge(v + side + 1);  // the triangles' diagonals
      }
  m.col_start.assign(m.n + 1, 0);
  for (const auto& [rc, v] : m.entries) ++m.col_start[rc.second + 1];
  for (int j = 0; j < m.n; ++j) m.col_start[j + 1] += m.col_start[j];
  std::vector<int> fill(m.col_start.begin(), m.col_start.end() - 1);
  m.col_rows.resize(m.entries.size());
  m.values.resize(m.entries.size());
  // std::map orders by (row, col): rows come out sorted within each column.
  for (const auto& [rc, v] : m.entries) {
    const int q = fill[rc.second]++;
    m.col_rows[q] = rc.first, m.values[q] = v;
  }
  return m;
}

void set_values(SparseCholesky& chol, const Matrix& m) { std::copy(m.values.begin(), m.values.end(), chol.values()); }

/// The lower-triangular entries of every supernode (the strict upper part of a diagonal block is
/// not part of L).
std::vector<double> lower_entries(const cholmod_factor* L) {
  const int* super = static_cast<const int*>(L->super);
  const int* pi = static_cast<const int*>(L->pi);
  const int* px = static_cast<const int*>(L->px);
  const double* x = static_cast<const double*>(L->x);
  std::vector<double> out;
  for (size_t s = 0; s < L->nsuper; ++s) {
    const int nscol = super[s + 1] - super[s], nsrow = pi[s + 1] - pi[s];
    for (int j = 0; j < nscol; ++j)
      for (int i = j; i < nsrow; ++i) out.push_back(x[px[s] + size_t(j) * nsrow + i]);
  }
  return out;
}

TEST(SupernodalFactorization, EqualsCholmodsFactorUpToRounding) {
  ASSERT_TRUE(supernodal_factorization_available()) << "BLAS/LAPACK not found beside CHOLMOD";
  for (auto [side, copies] : {std::pair{230, 1}, std::pair{90, 3}}) {
    const Matrix m = grid_laplacian(side, copies, 1e-3, 7);
    SparseCholesky chol(m.n, m.col_start, m.col_rows, Ordering::Metis, {}, "test");
    set_values(chol, m);
    chol.factorize_with("the test matrix", false);  // CHOLMOD
    const std::vector<double> reference = lower_entries(chol.factor());
    set_values(chol, m);
    std::fill(static_cast<double*>(chol.factor()->x), static_cast<double*>(chol.factor()->x) + chol.factor_size(), 7.0);
    chol.factorize_with("the test matrix", true);
    ASSERT_TRUE(chol.factorized());
    const std::vector<double> ours = lower_entries(chol.factor());
    ASSERT_EQ(ours.size(), reference.size());
    double scale = 0, diff = 0;
    for (size_t i = 0; i < ours.size(); ++i)
      scale = std::max(scale, std::fabs(reference[i])), diff = std::max(diff, std::fabs(ours[i] - reference[i]));
    EXPECT_GT(scale, 0);
    EXPECT_LE(diff, 1e-12 * scale) << side << " x " << side << " x " << copies;
    EXPECT_GT(chol.factor()->nsuper, 100u);  // a real tree: many tasks
  }
}

TEST(SupernodalFactorization, SolvesTheSystem) {
  const Matrix m = grid_laplacian(120, 2, 1e-2, 11);
  SparseCholesky chol(m.n, m.col_start, m.col_rows, Ordering::Metis, {}, "test");
  set_values(chol, m);
  chol.factorize_with("the test matrix", true);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<double> x_true(m.n), b(m.n, 0.0), x(m.n);
  for (double& v : x_true) v = u(rng);
  for (const auto& [rc, v] : m.entries) {  // b = A x_true (symmetric)
    b[rc.first] += v * x_true[rc.second];
    if (rc.first != rc.second) b[rc.second] += v * x_true[rc.first];
  }
  chol.solve(b.data(), 1, x.data());
  double err = 0;
  for (int i = 0; i < m.n; ++i) err = std::max(err, std::fabs(x[i] - x_true[i]));
  EXPECT_LT(err, 1e-8);
}

TEST(SupernodalFactorization, RefusesAMatrixThatIsNotPositiveDefinite) {
  Matrix m = grid_laplacian(60, 1, 1e-3, 5);
  // One vertex's diagonal made negative: no longer SPD.
  for (size_t q = 0; q < m.values.size(); ++q)
    if (m.col_rows[q] == 1000 && m.col_start[1000] <= int(q) && int(q) < m.col_start[1001]) m.values[q] = -5;
  SparseCholesky chol(m.n, m.col_start, m.col_rows, Ordering::Metis, {}, "test");
  set_values(chol, m);
  EXPECT_THROW(chol.factorize_with("the test matrix", true), SolverError);
  EXPECT_FALSE(chol.factorized());
  EXPECT_LT(chol.factor()->minor, chol.factor()->n);
}

}  // namespace
}  // namespace polychrome::numerics
