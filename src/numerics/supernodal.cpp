#include "supernodal.h"

#include <algorithm>

#include <tbb/parallel_for.h>

namespace polychrome::numerics {

namespace {

/// A supernode's children run as parallel tasks when at least two of their subtrees hold more
/// entries of L than this (smaller subtrees are not worth a task).
constexpr double kParallelSubtreeEntries = 200000;

void backward_supernode(const Supernodes& L, int k, RowMatrix& X, RowMatrix& below, RowMatrix& Xs) {
  const int K = static_cast<int>(X.cols());
  const int k1 = L.super[k], nscol = L.super[k + 1] - k1, nsrow = L.pi[k + 1] - L.pi[k];
  Eigen::Map<const Eigen::MatrixXd> Lk(L.x + L.px[k], nsrow, nscol);
  Xs = X.middleRows(k1, nscol);
  if (nsrow > nscol) {
    const int nb = nsrow - nscol;
    const int* rows = L.s + L.pi[k] + nscol;
    below.resize(nb, K);
    for (int i = 0; i < nb; ++i) below.row(i) = X.row(rows[i]);
    Xs.noalias() -= Lk.bottomRows(nb).transpose() * below;
  }
  Lk.topRows(nscol).transpose().triangularView<Eigen::Upper>().solveInPlace(Xs);
  X.middleRows(k1, nscol) = Xs;
}

void backward_subtree(const Supernodes& L, int root, RowMatrix& X) {
  RowMatrix below, Xs;
  std::vector<int> stack = {root};
  while (!stack.empty()) {
    const int k = stack.back();
    stack.pop_back();
    backward_supernode(L, k, X, below, Xs);
    const int c0 = L.child_offset[k], c1 = L.child_offset[k + 1];
    // Large independent subtrees in parallel, the rest in this task.
    int big = 0;
    for (int c = c0; c < c1; ++c) big += L.work[L.children[c]] > kParallelSubtreeEntries;
    if (big >= 2) {
      tbb::parallel_for(c0, c1, [&](int c) { backward_subtree(L, L.children[c], X); });
    } else {
      for (int c = c0; c < c1; ++c) stack.push_back(L.children[c]);
    }
  }
}

}  // namespace

void Supernodes::build(const cholmod_factor* L) {
  n = static_cast<int>(L->n);
  nsuper = static_cast<int>(L->nsuper);
  super = static_cast<const int*>(L->super);
  pi = static_cast<const int*>(L->pi);
  px = static_cast<const int*>(L->px);
  s = static_cast<const int*>(L->s);
  x = static_cast<const double*>(L->x);
  of_column.assign(n, -1);
  parent.assign(nsuper, -1);
  for (int k = 0; k < nsuper; ++k)
    for (int j = super[k]; j < super[k + 1]; ++j) of_column[j] = k;
  for (int k = 0; k < nsuper; ++k) {
    const int nscol = super[k + 1] - super[k], nsrow = pi[k + 1] - pi[k];
    if (nsrow > nscol) parent[k] = of_column[s[pi[k] + nscol]];
  }
  child_offset.assign(nsuper + 1, 0);
  for (int k = 0; k < nsuper; ++k)
    if (parent[k] >= 0) ++child_offset[parent[k] + 1];
  for (int k = 0; k < nsuper; ++k) child_offset[k + 1] += child_offset[k];
  children.assign(child_offset[nsuper], 0);
  std::vector<int> fill(child_offset.begin(), child_offset.end() - 1);
  work.assign(nsuper, 0.0);
  for (int k = 0; k < nsuper; ++k) {  // children before parents
    if (parent[k] >= 0) children[fill[parent[k]]++] = k;
    work[k] += double(pi[k + 1] - pi[k]) * (super[k + 1] - super[k]);
    if (parent[k] >= 0) work[parent[k]] += work[k];
  }
}

bool PathSolve::run(const Supernodes& L, const std::vector<std::vector<std::pair<int, double>>>& columns,
                    size_t max_values, double max_flops) {
  m = static_cast<int>(columns.size());
  offset.assign(L.nsuper, -1);
  visited.clear();
  for (const auto& col : columns)
    for (const auto& [row, v] : col)
      for (int k = L.of_column[row]; k >= 0 && offset[k] == -1; k = L.parent[k]) offset[k] = -2, visited.push_back(k);
  std::sort(visited.begin(), visited.end());
  size_t total = 0;
  double flops = 0;
  for (int k : visited) {
    const size_t nscol = L.super[k + 1] - L.super[k];
    offset[k] = static_cast<int>(total), total += nscol * m;
    flops += 2.0 * double(L.pi[k + 1] - L.pi[k]) * double(nscol) * m;  // the triangular solve and the update
  }
  const double rows = double(total) / std::max(m, 1);
  flops += 2.0 * rows * double(m) * m;  // the inner products Zᵀ Z
  if (total > max_values || flops > max_flops) return false;
  z.assign(total, 0.0);
  for (int c = 0; c < m; ++c)
    for (const auto& [row, v] : columns[c]) {
      const int k = L.of_column[row], nscol = L.super[k + 1] - L.super[k];
      z[offset[k] + size_t(c) * nscol + (row - L.super[k])] += v;
    }
  Eigen::MatrixXd below;
  for (int k : visited) {
    const int k1 = L.super[k], nscol = L.super[k + 1] - k1, nsrow = L.pi[k + 1] - L.pi[k];
    Eigen::Map<const Eigen::MatrixXd> Lk(L.x + L.px[k], nsrow, nscol);
    Eigen::Map<Eigen::MatrixXd> Y(z.data() + offset[k], nscol, m);
    Lk.topRows(nscol).triangularView<Eigen::Lower>().solveInPlace(Y);
    if (nsrow == nscol) continue;
    below.noalias() = Lk.bottomRows(nsrow - nscol) * Y;
    const int* rows_below = L.s + L.pi[k] + nscol;
    for (int i = 0; i < nsrow - nscol; ++i) {
      const int r = rows_below[i], t = L.of_column[r], tcol = L.super[t + 1] - L.super[t];
      double* dst = z.data() + offset[t] + (r - L.super[t]);
      for (int c = 0; c < m; ++c) dst[size_t(c) * tcol] -= below(i, c);
    }
  }
  return true;
}

void PathSolve::gather(const Supernodes& L, std::vector<int>* rows, Eigen::MatrixXd* Z) const {
  rows->clear();
  for (int k : visited)
    for (int j = L.super[k]; j < L.super[k + 1]; ++j) rows->push_back(j);
  Z->resize(rows->size(), m);
  size_t r0 = 0;
  for (int k : visited) {
    const int nscol = L.super[k + 1] - L.super[k];
    Z->middleRows(r0, nscol) = Eigen::Map<const Eigen::MatrixXd>(z.data() + offset[k], nscol, m);
    r0 += nscol;
  }
}

void backward_solve(const Supernodes& L, RowMatrix& X) {
  for (int k = 0; k < L.nsuper; ++k)
    if (L.parent[k] < 0) backward_subtree(L, k, X);
}

}  // namespace polychrome::numerics
