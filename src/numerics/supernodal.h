// polychrome — internal: kernels on a CHOLMOD supernodal LLᵀ factor that CHOLMOD itself does not
// offer: a forward solve restricted to the elimination-tree paths of a few sparse right-hand
// sides, and a backward solve of many right-hand sides at once with independent subtrees in
// parallel. The incremental updates of the propagation system (capacitance solves) use them.
#pragma once

#include <cholmod.h>

#include <utility>
#include <vector>

#include <Eigen/Dense>

namespace polychrome::numerics {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Read-only view of a CHOLMOD supernodal LLᵀ factor and its supernodal elimination tree.
struct Supernodes {
  int n = 0, nsuper = 0;
  const int *super = nullptr, *pi = nullptr, *px = nullptr, *s = nullptr;
  const double* x = nullptr;
  std::vector<int> of_column;               ///< column → supernode
  std::vector<int> parent;                  ///< supernode → parent supernode, −1 at a root
  std::vector<int> child_offset, children;  ///< supernodal tree, CSR
  std::vector<double> work;                 ///< entries of L in each supernode's subtree

  void build(const cholmod_factor* L);
};

/// Z = L⁻¹ B for a sparse B (m columns; rows in the factor's order), kept only on the
/// supernodes that the forward solve reaches: the ancestors of the supernodes holding B's rows.
struct PathSolve {
  std::vector<int> visited;  ///< supernodes, ascending (a topological order: parents come later)
  std::vector<int> offset;   ///< supernode → offset of its block (nscol × m, column-major), −1
  std::vector<double> z;
  int m = 0;

  /// False (nothing computed) when Z would need more than max_values doubles or the solve
  /// would cost more than max_flops (the caller refactorizes instead).
  bool run(const Supernodes& L, const std::vector<std::vector<std::pair<int, double>>>& columns, size_t max_values,
           double max_flops);
  /// Dense copy of the reached rows: returns the rows (factor order) and Z restricted to them.
  void gather(const Supernodes& L, std::vector<int>* rows, Eigen::MatrixXd* Z) const;
};

/// Solves Lᵀ X = Y in place for X (#n × K, row-major, factor order), every supernode after its
/// ancestors. Row-major K-vectors keep the gathers of the rows below a supernode contiguous;
/// independent subtrees run as parallel TBB tasks.
void backward_solve(const Supernodes& L, RowMatrix& X);

}  // namespace polychrome::numerics
