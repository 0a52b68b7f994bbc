// Saved factor values taken as a factorization (the preprocessing cache's cached start): copied
// or written straight into the factor's own memory, also where the analysis allocated none (the
// large factors' path, taken here by a small matrix), and refused when they do not fit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <vector>

#include "../../src/numerics/sparse_cholesky.h"

namespace polychrome::numerics {
namespace {

/// A weighted Laplacian of a triangulated side × side grid plus 0.01·I (upper CSC).
struct Grid {
  int n = 0;
  std::vector<int> col_start, col_rows;
  std::vector<double> values;
};

Grid grid(int side) {
  Grid g;
  g.n = side * side;
  std::vector<std::vector<std::pair<int, double>>> cols(g.n);  // (row <= col, value)
  std::vector<double> diag(g.n, 0.01);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> w(0.1, 1.0);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const int v = y * side + x;
      for (int u : {x + 1 < side ? v + 1 : -1, y + 1 < side ? v + side : -1, x + 1 < side && y + 1 < side ? v + side + 1 : -1})
        if (u >= 0) {
          const double e = w(rng);
          cols[u].push_back({v, -e});
          diag[u] += e, diag[v] += e;
        }
    }
  g.col_start.push_back(0);
  for (int j = 0; j < g.n; ++j) {
    std::sort(cols[j].begin(), cols[j].end());
    for (const auto& [i, x] : cols[j]) g.col_rows.push_back(i), g.values.push_back(x);
    g.col_rows.push_back(j), g.values.push_back(diag[j]);
    g.col_start.push_back(static_cast<int>(g.col_rows.size()));
  }
  return g;
}

std::vector<double> solve(SparseCholesky& chol, const std::vector<double>& b) {
  std::vector<double> x(b.size());
  chol.solve(b.data(), 1, x.data());
  return x;
}

TEST(SparseCholesky, SavedFactorValuesFillAFactorTheAnalysisDidNotAllocate) {
  const Grid g = grid(40);
  SparseCholesky ref(g.n, g.col_start, g.col_rows, Ordering::Metis, {}, "test");
  std::copy(g.values.begin(), g.values.end(), ref.values());
  ref.factorize("the test matrix");
  const std::vector<double> saved(ref.factor_values(), ref.factor_values() + ref.factor_size());
  std::vector<double> b(g.n);
  for (int i = 0; i < g.n; ++i) b[i] = std::sin(0.1 * i);
  const std::vector<double> expected = solve(ref, b);
  for (bool reserved : {true, false}) {
    SCOPED_TRACE(reserved ? "numeric memory allocated at the analysis" : "no numeric memory before the fill");
    // A saved order (a cache's) and, for the second, no numeric memory from the analysis: the path
    // of a factor above kReserveAtAnalysisBytes (at 6.4M faces 1.7 GiB).
    SparseCholesky loaded(g.n, g.col_start, g.col_rows, Ordering::Given, ref.ordering(), "test",
                          reserved ? SparseCholesky::kReserveAtAnalysisBytes : 0);
    EXPECT_EQ(loaded.factor()->x != nullptr, reserved);
    std::copy(g.values.begin(), g.values.end(), loaded.values());
    int calls = 0;
    // Sizes that do not fit the analysis: refused, fill never called, nothing factorized.
    auto fill = [&](double* x) { ++calls, std::memcpy(x, saved.data(), saved.size() * sizeof(double)); };
    EXPECT_FALSE(loaded.fill_factor_values(saved.size() + 1, ref.num_supernodes(), fill));
    EXPECT_FALSE(loaded.fill_factor_values(saved.size(), ref.num_supernodes() + 1, fill));
    EXPECT_EQ(calls, 0);
    EXPECT_FALSE(loaded.factorized());
    ASSERT_TRUE(loaded.fill_factor_values(saved.size(), ref.num_supernodes(), fill));
    EXPECT_EQ(calls, 1);
    EXPECT_TRUE(loaded.factorized());
    EXPECT_EQ(solve(loaded, b), expected);  // the same factor: the same bits
    // The copying variant takes the same path.
    SparseCholesky copied(g.n, g.col_start, g.col_rows, Ordering::Given, ref.ordering(), "test",
                          reserved ? SparseCholesky::kReserveAtAnalysisBytes : 0);
    std::copy(g.values.begin(), g.values.end(), copied.values());
    ASSERT_TRUE(copied.set_factor_values(saved.data(), saved.size(), ref.num_supernodes()));
    EXPECT_EQ(solve(copied, b), expected);
  }
}

TEST(SparseCholesky, AFillThatThrowsLeavesNoFactorization) {
  const Grid g = grid(20);
  SparseCholesky chol(g.n, g.col_start, g.col_rows, Ordering::Metis, {}, "test", 0);
  std::copy(g.values.begin(), g.values.end(), chol.values());
  const size_t count = chol.factor()->xsize, nsuper = chol.num_supernodes();
  EXPECT_THROW(chol.fill_factor_values(count, nsuper, [](double*) { throw std::runtime_error("truncated"); }),
               std::runtime_error);
  EXPECT_FALSE(chol.factorized());
  chol.factorize("the test matrix");  // and a factorization still works afterwards
  EXPECT_TRUE(chol.factorized());
}

}  // namespace
}  // namespace polychrome::numerics
