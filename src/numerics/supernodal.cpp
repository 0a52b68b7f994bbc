#include "supernodal.h"

#include <algorithm>

#include <tbb/parallel_for.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

namespace polychrome::numerics {
namespace {

/// A supernode's children run as parallel tasks when at least two of their subtrees hold more
/// entries of L than this (smaller subtrees are not worth a task).
constexpr double kParallelSubtreeEntries = 200000;

// Narrow right-hand sides (W = 4 or 8 columns, row-major): hand-written kernels. Eigen's product
// first copies (packs) the block of L, which for a few right-hand sides costs as much as the
// product, and its triangular solve of a supernode's diagonal block does the same.

/// out[q·W + c] −= Σ_{i<len} l[q·ld + i] · B[i·W + c] for q < nq ≤ 4 columns of L (each read once,
/// in order) and W = 4V right-hand sides (B's rows contiguous).
template <int V>
void subtract_columns_portable(const double* l, size_t ld, int nq, int len, const double* B, double* out) {
  constexpr int W = 4 * V;
  for (int q = 0; q < nq; ++q) {
    const double* lq = l + q * ld;
    double a[W] = {}, b[W] = {};
    int i = 0;
    for (; i + 2 <= len; i += 2)
      for (int c = 0; c < W; ++c) a[c] += lq[i] * B[size_t(i) * W + c], b[c] += lq[i + 1] * B[size_t(i + 1) * W + c];
    for (; i < len; ++i)
      for (int c = 0; c < W; ++c) a[c] += lq[i] * B[size_t(i) * W + c];
    for (int c = 0; c < W; ++c) out[size_t(q) * W + c] -= a[c] + b[c];
  }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define POLYCHROME_AVX2_KERNELS 1
/// The same with AVX2 + FMA (chosen at run time): four columns of L against one row of B per step,
/// 4·V independent vector sums (8 for V = 1: two rows per step).
template <int V>
__attribute__((target("avx2,fma"))) void subtract_columns_avx2(const double* l, size_t ld, int nq, int len,
                                                                const double* B, double* out) {
  constexpr int W = 4 * V;
  if (nq == 4) {
    // Named accumulators (an array of them is spilled to the stack by GCC).
    const double *l0 = l, *l1 = l + ld, *l2 = l + 2 * ld, *l3 = l + 3 * ld;
    __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0, c0 = a0, c1 = a0, c2 = a0, c3 = a0;
    int i = 0;
    if constexpr (V == 1) {  // two rows per step: 8 independent sums
      for (; i + 2 <= len; i += 2) {
        const __m256d b = _mm256_loadu_pd(B + size_t(i) * W), d = _mm256_loadu_pd(B + size_t(i + 1) * W);
        a0 = _mm256_fmadd_pd(_mm256_broadcast_sd(l0 + i), b, a0);
        a1 = _mm256_fmadd_pd(_mm256_broadcast_sd(l1 + i), b, a1);
        a2 = _mm256_fmadd_pd(_mm256_broadcast_sd(l2 + i), b, a2);
        a3 = _mm256_fmadd_pd(_mm256_broadcast_sd(l3 + i), b, a3);
        c0 = _mm256_fmadd_pd(_mm256_broadcast_sd(l0 + i + 1), d, c0);
        c1 = _mm256_fmadd_pd(_mm256_broadcast_sd(l1 + i + 1), d, c1);
        c2 = _mm256_fmadd_pd(_mm256_broadcast_sd(l2 + i + 1), d, c2);
        c3 = _mm256_fmadd_pd(_mm256_broadcast_sd(l3 + i + 1), d, c3);
      }
      for (; i < len; ++i) {
        const __m256d b = _mm256_loadu_pd(B + size_t(i) * W);
        a0 = _mm256_fmadd_pd(_mm256_broadcast_sd(l0 + i), b, a0);
        a1 = _mm256_fmadd_pd(_mm256_broadcast_sd(l1 + i), b, a1);
        a2 = _mm256_fmadd_pd(_mm256_broadcast_sd(l2 + i), b, a2);
        a3 = _mm256_fmadd_pd(_mm256_broadcast_sd(l3 + i), b, a3);
      }
      a0 = _mm256_add_pd(a0, c0), a1 = _mm256_add_pd(a1, c1), a2 = _mm256_add_pd(a2, c2), a3 = _mm256_add_pd(a3, c3);
      _mm256_storeu_pd(out, _mm256_sub_pd(_mm256_loadu_pd(out), a0));
      _mm256_storeu_pd(out + W, _mm256_sub_pd(_mm256_loadu_pd(out + W), a1));
      _mm256_storeu_pd(out + 2 * W, _mm256_sub_pd(_mm256_loadu_pd(out + 2 * W), a2));
      _mm256_storeu_pd(out + 3 * W, _mm256_sub_pd(_mm256_loadu_pd(out + 3 * W), a3));
    } else {  // V == 2: the two halves of a row (a: columns 0-3, c: 4-7)
      for (; i < len; ++i) {
        const __m256d b = _mm256_loadu_pd(B + size_t(i) * W), d = _mm256_loadu_pd(B + size_t(i) * W + 4);
        const __m256d x0 = _mm256_broadcast_sd(l0 + i), x1 = _mm256_broadcast_sd(l1 + i);
        const __m256d x2 = _mm256_broadcast_sd(l2 + i), x3 = _mm256_broadcast_sd(l3 + i);
        a0 = _mm256_fmadd_pd(x0, b, a0), c0 = _mm256_fmadd_pd(x0, d, c0);
        a1 = _mm256_fmadd_pd(x1, b, a1), c1 = _mm256_fmadd_pd(x1, d, c1);
        a2 = _mm256_fmadd_pd(x2, b, a2), c2 = _mm256_fmadd_pd(x2, d, c2);
        a3 = _mm256_fmadd_pd(x3, b, a3), c3 = _mm256_fmadd_pd(x3, d, c3);
      }
      const __m256d* acc[8] = {&a0, &c0, &a1, &c1, &a2, &c2, &a3, &c3};
      for (int q = 0; q < 8; ++q) {
        double* o = out + size_t(q / 2) * W + 4 * (q % 2);
        _mm256_storeu_pd(o, _mm256_sub_pd(_mm256_loadu_pd(o), *acc[q]));
      }
    }
    return;
  }
  for (int q = 0; q < nq; ++q) {
    const double* lq = l + q * ld;
    __m256d a[2][V];
    for (int u = 0; u < 2; ++u)
      for (int v = 0; v < V; ++v) a[u][v] = _mm256_setzero_pd();
    int i = 0;
    for (; i + 2 <= len; i += 2)
      for (int u = 0; u < 2; ++u) {
        const __m256d x = _mm256_broadcast_sd(lq + i + u);
        for (int v = 0; v < V; ++v) a[u][v] = _mm256_fmadd_pd(x, _mm256_loadu_pd(B + size_t(i + u) * W + 4 * v), a[u][v]);
      }
    for (; i < len; ++i) {
      const __m256d x = _mm256_broadcast_sd(lq + i);
      for (int v = 0; v < V; ++v) a[0][v] = _mm256_fmadd_pd(x, _mm256_loadu_pd(B + size_t(i) * W + 4 * v), a[0][v]);
    }
    for (int v = 0; v < V; ++v) {
      double* o = out + size_t(q) * W + 4 * v;
      _mm256_storeu_pd(o, _mm256_sub_pd(_mm256_loadu_pd(o), _mm256_add_pd(a[0][v], a[1][v])));
    }
  }
}

bool has_avx2_fma() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return yes;
}
#endif

template <int V>
void subtract_columns(const double* l, size_t ld, int nq, int len, const double* B, double* out) {
#ifdef POLYCHROME_AVX2_KERNELS
  if (has_avx2_fma()) return subtract_columns_avx2<V>(l, ld, nq, len, B, out);
#endif
  subtract_columns_portable<V>(l, ld, nq, len, B, out);
}

/// Supernode k of Lᵀ X = Y for W = 4V right-hand sides: X_k −= L_bkᵀ X_b (the rows below gathered
/// once), then the diagonal block's back substitution, four columns at a time (each block's
/// update from the rows after it through subtract_columns, then its 4 × 4 triangle).
template <int V>
void backward_supernode_narrow(const Supernodes& L, int k, double* X, std::vector<double>& below) {
  constexpr int W = 4 * V;
  const int k1 = L.super[k], nscol = L.super[k + 1] - k1, nsrow = L.pi[k + 1] - L.pi[k], nb = nsrow - nscol;
  const double* Lx = L.x + L.px[k];
  double* Xk = X + size_t(k1) * W;
  if (nb > 0) {
    const int* rows = L.s + L.pi[k] + nscol;
    below.resize(size_t(nb) * W);
    for (int i = 0; i < nb; ++i) std::copy_n(X + size_t(rows[i]) * W, W, below.data() + size_t(i) * W);
    for (int j0 = 0; j0 < nscol; j0 += 4)
      subtract_columns<V>(Lx + size_t(j0) * nsrow + nscol, nsrow, std::min(4, nscol - j0), nb, below.data(),
                          Xk + size_t(j0) * W);
  }
  for (int j0 = (nscol - 1) / 4 * 4; j0 >= 0; j0 -= 4) {
    const int j1 = std::min(j0 + 4, nscol);
    if (j1 < nscol)
      subtract_columns<V>(Lx + size_t(j0) * nsrow + j1, nsrow, j1 - j0, nscol - j1, Xk + size_t(j1) * W,
                          Xk + size_t(j0) * W);
    for (int j = j1 - 1; j >= j0; --j) {
      const double* lj = Lx + size_t(j) * nsrow;
      double* xj = Xk + size_t(j) * W;
      for (int i = j + 1; i < j1; ++i)
        for (int c = 0; c < W; ++c) xj[c] -= lj[i] * Xk[size_t(i) * W + c];
      for (int c = 0; c < W; ++c) xj[c] /= lj[j];
    }
  }
}

void backward_supernode(const Supernodes& L, int k, RowMatrix& X, RowMatrix& below, RowMatrix& Xs,
                        std::vector<double>& narrow) {
  const int K = static_cast<int>(X.cols());
  if (K == 4) return backward_supernode_narrow<1>(L, k, X.data(), narrow);
  if (K == 8) return backward_supernode_narrow<2>(L, k, X.data(), narrow);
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
  std::vector<double> narrow;
  std::vector<int> stack = {root};
  while (!stack.empty()) {
    const int k = stack.back();
    stack.pop_back();
    backward_supernode(L, k, X, below, Xs, narrow);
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
