// polychrome — Levin et al.'s constrained propagation system (Sec. 3.2, algorithm notes §5).
//
// Symmetric weights. The full-size matrix A(I) has identity rows for the set I (constrained
// vertices and components without a scribble) and Laplacian rows elsewhere, with the
// couplings to I moved to the right-hand side, so its pattern never changes: CHOLMOD analyzes
// it once (METIS) and each refactorization is numeric only (supernodal LLᵀ).
//
// Changing the constraints without refactorizing (capacitance / Woodbury on the last factor).
// Let A0 = A(I0) be the factorized "base" with solution X0, and the new constraint set differ
// by S (vertices newly constrained), R (no longer constrained) and relabeled vertices. With
// y = y_fixed + E_S λ + B τ (B: the couplings w_jr of the free neighbours j of R), the new
// solution is x = A0⁻¹ y + E_R τ: the rows of S become free sources λ chosen so that x_S = c_S,
// and the identity rows of R take values τ chosen so that their Laplacian rows hold. As
// A0⁻¹ = P'L⁻ᵀL⁻¹P, every quantity that fixes λ and τ is an inner product of Z = L⁻¹P[E_S E_N Δy],
// a forward solve restricted to the elimination-tree ancestors of S ∪ N ∪ supp Δy (a few
// supernodes), and a dense (|S|+|R|)² system; one full backward solve Lᵀ gives x. Cost: a
// stroke of 25 vertices ~ a tenth of a refactorization. Every such solve is checked against
// the residual of the new system and falls back to a refactorization if it is not tiny.
#include "polychrome/propagation/label_propagation.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <deque>
#include <string>


#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <suitesparse/cholmod.h>
#include <suitesparse/umfpack.h>

#include "../core/cholmod_memory.h"
#include "polychrome/error.h"

namespace polychrome {

namespace {

constexpr const char* kWhere = "propagation/label_propagation";

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::string format_g(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", x);
  return buf;
}

/// A cached result, keyed by its constraint set (for undo: removing the stroke just added).
struct CacheEntry {
  std::vector<int> vertices, labels, ids;
  LabelProbabilities result;
};

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Read-only view of a CHOLMOD supernodal LLᵀ factor and its supernodal elimination tree.
struct Supernodes {
  int n = 0, nsuper = 0;
  const int *super = nullptr, *pi = nullptr, *px = nullptr, *s = nullptr;
  const double* x = nullptr;
  std::vector<int> of_column;  // column → supernode
  std::vector<int> parent;     // supernode → parent supernode, −1 at a root
  std::vector<int> child_offset, children;  // supernodal tree, CSR
  std::vector<double> work;    // entries of L in each supernode's subtree

  void build(const cholmod_factor* L) {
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
};

/// Z = L⁻¹ B for a sparse B (m columns; rows in the factor's order), kept only on the
/// supernodes that the forward solve reaches: the ancestors of the supernodes holding B's rows.
struct PathSolve {
  std::vector<int> visited;  // supernodes, ascending (a topological order: parents come later)
  std::vector<int> offset;   // supernode → offset of its block (nscol × m, column-major), −1
  std::vector<double> z;
  int m = 0;

  /// False (nothing computed) when Z would need more than max_values doubles or the solve
  /// would cost more than max_flops (the caller refactorizes instead).
  bool run(const Supernodes& L, const std::vector<std::vector<std::pair<int, double>>>& columns, size_t max_values,
           double max_flops) {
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
      const int* rows = L.s + L.pi[k] + nscol;
      for (int i = 0; i < nsrow - nscol; ++i) {
        const int r = rows[i], t = L.of_column[r], tcol = L.super[t + 1] - L.super[t];
        double* dst = z.data() + offset[t] + (r - L.super[t]);
        for (int c = 0; c < m; ++c) dst[size_t(c) * tcol] -= below(i, c);
      }
    }
    return true;
  }

  /// Dense copy of the reached rows: returns the rows (factor order) and Z restricted to them.
  void gather(const Supernodes& L, std::vector<int>* rows, Eigen::MatrixXd* Z) const {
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
};

/// Solves Lᵀ X = Y in place for X (#V × K, row-major, factor order), every supernode after its
/// ancestors. Row-major K-vectors keep the gathers of the rows below a supernode contiguous;
/// independent subtrees run as parallel TBB tasks.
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
    for (int c = c0; c < c1; ++c) big += L.work[L.children[c]] > 200000;
    if (big >= 2) {
      tbb::parallel_for(c0, c1, [&](int c) { backward_subtree(L, L.children[c], X); });
    } else {
      for (int c = c0; c < c1; ++c) stack.push_back(L.children[c]);
    }
  }
}

void backward_solve(const Supernodes& L, RowMatrix& X) {
  for (int k = 0; k < L.nsuper; ++k)
    if (L.parent[k] < 0) backward_subtree(L, k, X);
}

}  // namespace

struct LabelPropagator::Impl {
  PropagationOptions options;
  PropagationWeights weights;
  int n = 0;
  // Topology (copied: the propagator outlives nothing it does not own).
  std::vector<std::array<int, 2>> edges;
  std::vector<int> ring_offset, ring_vertex, ring_edge;
  std::vector<int> component;  // symmetric: components over edges with w > 0
  int num_components = 0;
  std::vector<double> degree;  // symmetric: Σ_j w_ij
  double analyze_seconds = 0;
  std::deque<CacheEntry> cache;

  // CHOLMOD state (symmetric weights).
  cholmod_common cc{};
  bool cholmod_started = false;
  cholmod_sparse* A = nullptr;         // n×n upper triangle, fixed pattern
  std::vector<int> entry_edge;         // per entry of A: the edge id, −1 on the diagonal
  cholmod_factor* factor = nullptr;    // the analysis, then the numeric factor of the base A(base_identity)
  bool factor_numeric = false;         // factor holds the factorization of the base
  double factor_flops = 0;             // flops of one numeric factorization (from the analysis)
  std::vector<int> iperm;              // vertex → position in the factor's ordering
  Supernodes supernodes;
  // The base: what `factor` was computed for, and its solution.
  std::vector<char> base_identity;  // identity rows (constrained or excluded)
  std::vector<int> base_label;      // label id per vertex, −1 when free or excluded
  std::vector<int> base_ids;        // label id of each column of base_x
  std::vector<double> base_x;       // #V × base_ids.size(), row-major, unclamped

  ~Impl() {
    if (cholmod_started) {
      if (factor) cholmod_free_factor(&factor, &cc);
      if (A) cholmod_free_sparse(&A, &cc);
      cholmod_finish(&cc);
    }
  }

  void check_cholmod(const char* what) {
    if (cc.status < CHOLMOD_OK)
      throw SolverError(std::string(kWhere) + ": " + what + " failed (CHOLMOD status " + std::to_string(cc.status) + ")");
  }

  /// Forgets the base solution; the factor's memory is kept for the next factorization.
  void invalidate_base() {
    pending = {};
    factor_numeric = false;
    base_x.clear();
    base_ids.clear();
    base_label.clear();
  }

  /// Degrees and components for symmetric weights.
  void prepare_symmetric() {
    const size_t ne = edges.size();
    degree.assign(n, 0.0);
    for (size_t e = 0; e < ne; ++e) degree[edges[e][0]] += weights.edge[e], degree[edges[e][1]] += weights.edge[e];
    // Components over the edges that carry weight.
    component.assign(n, -1);
    num_components = 0;
    std::vector<int> stack;
    for (int s = 0; s < n; ++s) {
      if (component[s] >= 0) continue;
      component[s] = num_components;
      stack.push_back(s);
      while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        for (int r = ring_offset[v]; r < ring_offset[v + 1]; ++r) {
          const int u = ring_vertex[r];
          if (component[u] < 0 && weights.edge[ring_edge[r]] > 0) component[u] = num_components, stack.push_back(u);
        }
      }
      ++num_components;
    }
  }

  /// The full-size pattern and its symbolic analysis (once: it depends on the mesh only).
  void analyze() {
    const size_t ne = edges.size();
    cholmod_start(&cc);
    cholmod_started = true;
    cc.supernodal = CHOLMOD_SUPERNODAL;
    cc.final_ll = true;
    // Relaxed supernode amalgamation (defaults 4/16/48, 0.8/0.1/0.05): larger dense blocks for
    // BLAS at the cost of a few explicit zeros; measured ~1.8x faster numeric factorization of
    // mesh Laplacians (200K vertices, METIS).
    cc.nrelax[0] = 16, cc.nrelax[1] = 48, cc.nrelax[2] = 128;
    cc.zrelax[0] = 0.9, cc.zrelax[1] = 0.3, cc.zrelax[2] = 0.1;
    if (options.ordering == FillOrdering::Given) {
      if (options.permutation.size() != size_t(n))
        throw InputError(kWhere, "permutation", std::to_string(options.permutation.size()) + " entries for " +
                                                    std::to_string(n) + " vertices");
      std::vector<char> seen(n, 0);
      for (int v : options.permutation) {
        if (v < 0 || v >= n || seen[v]) throw InputError(kWhere, "permutation", "not a permutation of the vertices");
        seen[v] = 1;
      }
      cc.nmethods = 1;
      cc.method[0].ordering = CHOLMOD_GIVEN;
      cc.postorder = false;  // the given order is already postordered
    } else if (options.ordering != FillOrdering::Auto) {
      cc.nmethods = 1;
      cc.method[0].ordering = options.ordering == FillOrdering::Metis ? CHOLMOD_METIS : CHOLMOD_AMD;
      cc.postorder = true;
    }
    // Full-size pattern: column j holds the neighbours i < j (one-rings are sorted) and j.
    const size_t nnz = ne + n;
    A = cholmod_allocate_sparse(n, n, nnz, /*sorted*/ 1, /*packed*/ 1, /*stype*/ 1, CHOLMOD_REAL, &cc);
    check_cholmod("allocating the matrix");
    int* Ap = static_cast<int*>(A->p);
    int* Ai = static_cast<int*>(A->i);
    entry_edge.resize(nnz);
    size_t p = 0;
    for (int j = 0; j < n; ++j) {
      Ap[j] = static_cast<int>(p);
      for (int r = ring_offset[j]; r < ring_offset[j + 1] && ring_vertex[r] < j; ++r)
        Ai[p] = ring_vertex[r], entry_edge[p] = ring_edge[r], ++p;
      Ai[p] = j, entry_edge[p] = -1, ++p;
    }
    Ap[n] = static_cast<int>(p);
    std::fill(static_cast<double*>(A->x), static_cast<double*>(A->x) + nnz, 1.0);  // values unused by the analysis
    auto t0 = std::chrono::steady_clock::now();
    factor = options.ordering == FillOrdering::Given
                 ? cholmod_analyze_p(A, const_cast<int*>(options.permutation.data()), nullptr, 0, &cc)
                 : cholmod_analyze(A, &cc);
    check_cholmod("the symbolic analysis");
    factor_flops = cc.fl > 0 ? cc.fl : 1e300;
    iperm.resize(n);
    const int* perm = static_cast<const int*>(factor->Perm);
    for (int k = 0; k < n; ++k) iperm[perm[k]] = k;
    // The numeric factor's memory, allocated and touched now (see core/cholmod_memory.h); ~140 MB
    // at 200K vertices, reused by every refactorization.
    detail::allocate_supernodal_factor(factor, cc);
    check_cholmod("allocating the factor");
    analyze_seconds = seconds_since(t0);
  }

  /// Values of the full-size matrix whose `identity` rows are identity rows and whose other
  /// rows are Laplacian rows without the couplings to identity rows (those go to the RHS).
  void fill_values(const std::vector<char>& identity) {
    const int* Ap = static_cast<const int*>(A->p);
    const int* Ai = static_cast<const int*>(A->i);
    double* Ax = static_cast<double*>(A->x);
    for (int j = 0; j < n; ++j)
      for (int p = Ap[j]; p < Ap[j + 1]; ++p) {
        const int i = Ai[p];
        if (entry_edge[p] < 0) Ax[p] = identity[j] ? 1.0 : degree[j];
        else Ax[p] = (identity[i] || identity[j]) ? 0.0 : -weights.edge[entry_edge[p]];
      }
  }

  void refactorize(const std::vector<char>& identity) {
    invalidate_base();
    fill_values(identity);
    cholmod_factorize(A, factor, &cc);
    check_cholmod("the Cholesky factorization");
    if (cc.status == CHOLMOD_NOT_POSDEF)
      throw SolverError(std::string(kWhere) + ": the propagation matrix is not positive definite (column " +
                        std::to_string(factor->minor) + ")");
    if (!factor->is_super || !factor->is_ll)
      throw SolverError(std::string(kWhere) + ": expected a supernodal LL' factorization");
    supernodes.build(factor);
    base_identity = identity;
    factor_numeric = true;
  }

  /// X (#V × K, row-major) = A(base)⁻¹ B for the constraints col_of (target column per vertex).
  void full_solve(const std::vector<int>& col_of, int K, std::vector<double>* X) {
    cholmod_dense* B = cholmod_zeros(n, K, CHOLMOD_REAL, &cc);
    check_cholmod("allocating the right-hand sides");
    double* Bx = static_cast<double*>(B->x);
    for (int v = 0; v < n; ++v) {
      if (col_of[v] >= 0) {
        Bx[v + size_t(col_of[v]) * n] = 1.0;
        continue;
      }
      if (base_identity[v]) continue;
      for (int r = ring_offset[v]; r < ring_offset[v + 1]; ++r) {
        const int u = ring_vertex[r];
        if (col_of[u] >= 0) Bx[v + size_t(col_of[u]) * n] += weights.edge[ring_edge[r]];
      }
    }
    cholmod_dense* Xd = cholmod_solve(CHOLMOD_A, factor, B, &cc);
    cholmod_free_dense(&B, &cc);
    check_cholmod("the triangular solves");
    const double* Xx = static_cast<const double*>(Xd->x);
    X->assign(size_t(n) * K, 0.0);
    for (int v = 0; v < n; ++v)
      for (int k = 0; k < K; ++k) (*X)[size_t(v) * K + k] = Xx[v + size_t(k) * n];
    cholmod_free_dense(&Xd, &cc);
  }

  /// The new solution from the base factorization (see the top of the file); false when the
  /// change is too large, the excluded components differ, or the result fails its residual check.
  bool solve_from_base(const std::vector<int>& col_of, const std::vector<int>& ids, const std::vector<char>& identity,
                       std::vector<double>* Xout, int* changed) {
    const int K = static_cast<int>(ids.size()), Kb = static_cast<int>(base_ids.size());
    std::vector<int> base_col(K, -1);  // target column → base column
    for (int k = 0; k < K; ++k)
      for (int b = 0; b < Kb; ++b)
        if (base_ids[b] == ids[k]) base_col[k] = b;
    auto target_col = [&](int id) {  // base label id → target column, −1 if gone
      for (int k = 0; k < K; ++k)
        if (ids[k] == id) return k;
      return -1;
    };
    std::vector<int> S, R, Q;
    for (int v = 0; v < n; ++v) {
      const bool c1 = col_of[v] >= 0, c0 = base_label[v] >= 0;
      const bool excluded = identity[v] && !c1, excluded_base = base_identity[v] && !c0;
      // A component left out now (no scribble) is untouched: the system is block-diagonal over
      // components, so its rows keep the base's constraints and are not part of the output.
      if (excluded && !excluded_base) continue;
      if (excluded != excluded_base) return false;  // a component excluded in the base is scribbled now
      if (c1 && !c0) S.push_back(v);
      else if (!c1 && c0) R.push_back(v);
      else if (c1 && c0 && ids[col_of[v]] != base_label[v]) Q.push_back(v);
    }
    *changed = static_cast<int>(S.size() + R.size() + Q.size());
    if (*changed > options.max_incremental_rows) return false;
    const int nS = static_cast<int>(S.size()), nR = static_cast<int>(R.size());
    std::vector<int> idx(n, -1);  // position in S, in R, or in N
    for (int i = 0; i < nS; ++i) idx[S[i]] = i;
    for (int i = 0; i < nR; ++i) idx[R[i]] = i;
    auto free_both = [&](int j) { return !identity[j] && !base_identity[j]; };  // F0 \ S ∩ F1
    // N: the free neighbours of R.
    std::vector<int> N;
    for (int r : R)
      for (int q = ring_offset[r]; q < ring_offset[r + 1]; ++q) {
        const int j = ring_vertex[q];
        if (free_both(j) && idx[j] < 0) idx[j] = static_cast<int>(N.size()), N.push_back(j);
      }
    const int nN = static_cast<int>(N.size());
    // Δy = y_fixed − y0 (sparse, K target columns).
    std::vector<std::vector<std::pair<int, double>>> dy(K);
    auto add = [&](int v, int k, double val) {
      if (k >= 0) dy[k].emplace_back(iperm[v], val);
    };
    for (int q : Q) {
      const int k1 = col_of[q], k0 = target_col(base_label[q]);
      add(q, k1, 1.0), add(q, k0, -1.0);
      for (int p = ring_offset[q]; p < ring_offset[q + 1]; ++p)
        if (free_both(ring_vertex[p])) {
          const double w = weights.edge[ring_edge[p]];
          add(ring_vertex[p], k1, w), add(ring_vertex[p], k0, -w);
        }
    }
    for (int r : R) {
      const int k0 = target_col(base_label[r]);
      add(r, k0, -1.0);
      for (int p = ring_offset[r]; p < ring_offset[r + 1]; ++p)
        if (free_both(ring_vertex[p])) add(ring_vertex[p], k0, -weights.edge[ring_edge[p]]);
    }
    for (int s : S)
      for (int p = ring_offset[s]; p < ring_offset[s + 1]; ++p) {
        const int j = ring_vertex[p];
        if (base_label[j] >= 0) add(s, target_col(base_label[j]), -weights.edge[ring_edge[p]]);
      }
    // Z = L⁻¹ P [E_S, E_N, Δy] on the reached supernodes.
    std::vector<std::vector<std::pair<int, double>>> cols;
    cols.reserve(nS + nN + K);
    for (int s : S) cols.push_back({{iperm[s], 1.0}});
    for (int j : N) cols.push_back({{iperm[j], 1.0}});
    for (auto& c : dy) cols.push_back(std::move(c));
    PathSolve ps;
    // Refactorize instead when Z would take over 128 MB or the update would cost more than
    // max_incremental_cost factorizations' flops (measured break-even ≈ 4-5 at 200K vertices:
    // time ≈ 0.08 s + 0.11 s × ratio against 0.6 s for a refactorization); tiny updates always pass.
    const double max_flops = std::max(options.max_incremental_cost * factor_flops, 5e7);
    if (!ps.run(supernodes, cols, size_t(16) << 20, max_flops)) return false;
    std::vector<int> rows;
    Eigen::MatrixXd Z;
    ps.gather(supernodes, &rows, &Z);
    // G = Zᵀ Z, symmetric: one triangle (a rank update, half the flops of a product), mirrored.
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(Z.cols(), Z.cols());
    G.selfadjointView<Eigen::Upper>().rankUpdate(Z.transpose());
    G.triangularView<Eigen::StrictlyLower>() = G.transpose();
    // x0 at S and N in target columns.
    auto x0 = [&](int v, int k) { return base_col[k] >= 0 ? base_x[size_t(v) * Kb + base_col[k]] : 0.0; };
    Eigen::MatrixXd BN = Eigen::MatrixXd::Zero(nN, nR);  // B_N(j, r) = w_jr
    Eigen::MatrixXd LR = Eigen::MatrixXd::Zero(nR, nR);  // D_R − W_RR
    Eigen::MatrixXd WRc = Eigen::MatrixXd::Zero(nR, K);  // W_{R,C1} c1
    for (int r : R) {
      LR(idx[r], idx[r]) = degree[r];
      for (int p = ring_offset[r]; p < ring_offset[r + 1]; ++p) {
        const int j = ring_vertex[p];
        const double w = weights.edge[ring_edge[p]];
        if (col_of[j] < 0 && base_label[j] >= 0) LR(idx[r], idx[j]) -= w;  // j ∈ R
        else if (col_of[j] >= 0) WRc(idx[r], col_of[j]) += w;
        else if (free_both(j)) BN(idx[j], idx[r]) = w;
      }
    }
    Eigen::MatrixXd xS(nS, K), xN(nN, K);
    for (int i = 0; i < nS; ++i)
      for (int k = 0; k < K; ++k) xS(i, k) = x0(S[i], k) + G(i, nS + nN + k);
    for (int i = 0; i < nN; ++i)
      for (int k = 0; k < K; ++k) xN(i, k) = x0(N[i], k) + G(nS + i, nS + nN + k);
    const Eigen::MatrixXd GSB = G.block(0, nS, nS, nN) * BN;
    const Eigen::MatrixXd GBB = BN.transpose() * G.block(nS, nS, nN, nN) * BN;
    Eigen::MatrixXd M(nS + nR, nS + nR), rhs(nS + nR, K);
    M.topLeftCorner(nS, nS) = G.topLeftCorner(nS, nS);
    M.topRightCorner(nS, nR) = GSB;
    M.bottomLeftCorner(nR, nS) = GSB.transpose();
    M.bottomRightCorner(nR, nR) = GBB - LR;
    for (int i = 0; i < nS; ++i)
      for (int k = 0; k < K; ++k) rhs(i, k) = (col_of[S[i]] == k ? 1.0 : 0.0) - xS(i, k);
    rhs.bottomRows(nR) = -(WRc + BN.transpose() * xN);
    Eigen::MatrixXd sol = nS + nR > 0 ? Eigen::MatrixXd(M.fullPivLu().solve(rhs)) : Eigen::MatrixXd(0, K);
    if (!sol.allFinite()) return false;
    // V = Z (coefficients): Δy columns as they are, λ on S, B_N τ on N.
    Eigen::MatrixXd coef = Eigen::MatrixXd::Zero(nS + nN + K, K);
    coef.topRows(nS) = sol.topRows(nS);
    coef.middleRows(nS, nN) = BN * sol.bottomRows(nR);
    coef.bottomRows(K).setIdentity();
    const Eigen::MatrixXd V = Z * coef;
    RowMatrix Y = RowMatrix::Zero(n, K);
    for (size_t u = 0; u < rows.size(); ++u) Y.row(rows[u]) = V.row(u);
    backward_solve(supernodes, Y);
    std::vector<double>& X = *Xout;
    X.resize(size_t(n) * K);
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 8192), [&](const tbb::blocked_range<int>& range) {
      for (int v = range.begin(); v != range.end(); ++v)
        for (int k = 0; k < K; ++k) X[size_t(v) * K + k] = x0(v, k) + Y(iperm[v], k);
    });
    for (int i = 0; i < nR; ++i)
      for (int k = 0; k < K; ++k) X[size_t(R[i]) * K + k] += sol(nS + i, k);
    // Residual of the new system on its free rows (relative to the row's degree).
    const double worst = tbb::parallel_reduce(
        tbb::blocked_range<int>(0, n, 8192), 0.0,
        [&](const tbb::blocked_range<int>& range, double acc) {
          for (int i = range.begin(); i != range.end(); ++i) {
            if (identity[i]) continue;
            for (int k = 0; k < K; ++k) {
              double r = degree[i] * X[size_t(i) * K + k];
              for (int p = ring_offset[i]; p < ring_offset[i + 1]; ++p) {
                const int j = ring_vertex[p];
                const double xj = col_of[j] >= 0 ? (col_of[j] == k ? 1.0 : 0.0) : X[size_t(j) * K + k];
                r -= weights.edge[ring_edge[p]] * xj;
              }
              const double rel = degree[i] > 0 ? std::abs(r) / degree[i] : std::abs(r);
              acc = std::isfinite(rel) ? std::max(acc, rel) : INFINITY;
            }
          }
          return acc;
        },
        [](double a, double b) { return std::max(a, b); });
    return worst <= options.incremental_tolerance;
  }

  /// The constraints of the last solve when it was an update (what rebase() factorizes).
  struct Pending {
    std::vector<int> col_of, ids;
    std::vector<char> identity;
  } pending;

  /// Factorizes at these constraints and makes them the base; X = the solution. Returns the
  /// factorization's seconds.
  double factor_at(const std::vector<int>& col_of, const std::vector<int>& ids, const std::vector<char>& identity,
                   std::vector<double>* X) {
    const auto t0 = std::chrono::steady_clock::now();
    refactorize(identity);
    const double seconds = seconds_since(t0);
    full_solve(col_of, static_cast<int>(ids.size()), X);
    base_label.assign(n, -1);
    for (int v = 0; v < n; ++v)
      if (col_of[v] >= 0) base_label[v] = ids[col_of[v]];
    base_ids = ids;
    base_x = *X;
    return seconds;
  }

  LabelProbabilities solve_symmetric(const std::vector<int>& vertices, const std::vector<int>& labels,
                                     const std::vector<int>& ids) {
    const int K = static_cast<int>(ids.size());
    LabelProbabilities out;
    out.num_labels = K;
    std::vector<int> col_of(n, -1);
    for (size_t q = 0; q < vertices.size(); ++q) col_of[vertices[q]] = labels[q];
    // Components without any scribble are excluded: identity rows, uncolored.
    std::vector<char> has_scribble(num_components, 0);
    for (int v : vertices) has_scribble[component[v]] = 1;
    std::vector<char> identity(n, 0);
    out.colored.assign(n, 1);
    for (int v = 0; v < n; ++v) {
      if (!has_scribble[component[v]]) identity[v] = 1, out.colored[v] = 0, ++out.uncolored;
      if (col_of[v] >= 0) identity[v] = 1;
    }
    auto t0 = std::chrono::steady_clock::now();
    std::vector<double> X;
    bool done = false;
    if (factor_numeric && options.incremental && !base_label.empty()) {
      done = solve_from_base(col_of, ids, identity, &X, &out.changed_rows);
      out.incremental = done;
    }
    if (done) {
      pending = {col_of, ids, identity};  // rebase() can make it the base
    } else {
      pending = {};
      out.factor_seconds = factor_at(col_of, ids, identity, &X);
      t0 = std::chrono::steady_clock::now();
      out.changed_rows = n;
    }
    out.solve_seconds = seconds_since(t0);
    out.p.assign(size_t(n) * K, 0.0);
    double min_p = 0;
    bool finite = true;
    for (int v = 0; v < n; ++v) {
      if (!out.colored[v]) continue;
      double* row = &out.p[size_t(v) * K];
      if (col_of[v] >= 0) {
        row[col_of[v]] = 1.0;  // exact, whatever the rounding
        continue;
      }
      for (int k = 0; k < K; ++k) {
        const double x = X[size_t(v) * K + k];
        finite &= std::isfinite(x);
        min_p = std::min(min_p, x);
        row[k] = std::clamp(x, 0.0, 1.0);
      }
    }
    if (!finite) throw SolverError(std::string(kWhere) + ": the solve produced non-finite values");
    // The maximum principle: P is a convex combination (up to rounding).
    assert(min_p >= -1e-9);
    (void)min_p;
    return out;
  }

  LabelProbabilities solve_literal(const std::vector<int>& vertices, const std::vector<int>& labels, int K) {
    LabelProbabilities out;
    out.num_labels = K;
    auto t0 = std::chrono::steady_clock::now();
    std::vector<int> label_of(n, -1);
    for (size_t q = 0; q < vertices.size(); ++q) label_of[vertices[q]] = labels[q];
    const double zero = options.literal_zero;
    auto ring_index = [&](int i, int u) {  // position of u in i's (sorted) one-ring
      auto b = ring_vertex.begin() + ring_offset[i], e = ring_vertex.begin() + ring_offset[i + 1];
      auto it = std::lower_bound(b, e, u);
      return (it != e && *it == u) ? int(it - ring_vertex.begin()) : -1;
    };
    // Free vertices whose walk reaches a scribble: reverse BFS along steps i → u with k_iu > 0.
    std::vector<char> reach(n, 0);
    std::vector<int> queue(vertices.begin(), vertices.end());
    for (int v : vertices) reach[v] = 1;
    for (size_t head = 0; head < queue.size(); ++head) {
      const int u = queue[head];
      for (int r = ring_offset[u]; r < ring_offset[u + 1]; ++r) {
        const int i = ring_vertex[r];
        if (reach[i]) continue;
        const int ri = ring_index(i, u);
        if (ri >= 0 && weights.ring[ri] > zero) reach[i] = 1, queue.push_back(i);
      }
    }
    out.colored.assign(n, 1);
    std::vector<int> index(n, -1);  // free reachable vertex → row of the reduced system
    int m = 0;
    for (int v = 0; v < n; ++v) {
      if (!reach[v]) out.colored[v] = 0, ++out.uncolored;
      else if (label_of[v] < 0) index[v] = m++;
    }
    out.p.assign(size_t(n) * K, 0.0);
    for (int v : vertices) out.p[size_t(v) * K + label_of[v]] = 1.0;
    out.changed_rows = m;
    if (m == 0) {
      out.factor_seconds = seconds_since(t0);
      return out;
    }
    // (I − K_RR) x = K_RC c, k restricted to reachable neighbours and renormalized. CSC by
    // columns: build by rows (triplets) then compress.
    std::vector<int> Ti, Tj;
    std::vector<double> Tx, rhs(size_t(m) * K, 0.0);
    for (int i = 0; i < n; ++i) {
      if (index[i] < 0) continue;
      double sum = 0;
      for (int r = ring_offset[i]; r < ring_offset[i + 1]; ++r)
        if (reach[ring_vertex[r]] && weights.ring[r] > zero) sum += weights.ring[r];
      Ti.push_back(index[i]), Tj.push_back(index[i]), Tx.push_back(1.0);
      for (int r = ring_offset[i]; r < ring_offset[i + 1]; ++r) {
        const int u = ring_vertex[r];
        if (!reach[u] || !(weights.ring[r] > zero)) continue;
        const double k = weights.ring[r] / sum;
        if (label_of[u] >= 0) rhs[size_t(label_of[u]) * m + index[i]] += k;
        else Ti.push_back(index[i]), Tj.push_back(index[u]), Tx.push_back(-k);
      }
    }
    const int nz = static_cast<int>(Tx.size());
    std::vector<int> Ap(m + 1), Ai(nz);
    std::vector<double> Ax(nz);
    int status = umfpack_di_triplet_to_col(m, m, nz, Ti.data(), Tj.data(), Tx.data(), Ap.data(), Ai.data(), Ax.data(),
                                           nullptr);
    if (status != UMFPACK_OK) throw SolverError(std::string(kWhere) + ": UMFPACK could not assemble the system");
    double control[UMFPACK_CONTROL], info[UMFPACK_INFO];
    umfpack_di_defaults(control);
    void *sym = nullptr, *num = nullptr;
    status = umfpack_di_symbolic(m, m, Ap.data(), Ai.data(), Ax.data(), &sym, control, info);
    if (status == UMFPACK_OK) status = umfpack_di_numeric(Ap.data(), Ai.data(), Ax.data(), sym, &num, control, info);
    if (sym) umfpack_di_free_symbolic(&sym);
    const double rcond = info[UMFPACK_RCOND];
    if (status != UMFPACK_OK || !(rcond > 1e-13)) {
      if (num) umfpack_di_free_numeric(&num);
      throw SolverError(std::string(kWhere) +
                        ": Eq. 4 (literal weights) gives a singular propagation system (UMFPACK status " +
                        std::to_string(status) + ", rcond " + format_g(rcond) +
                        "): the weights concentrate on single neighbours and form closed loops; use the global weights");
    }
    out.factor_seconds = seconds_since(t0);
    t0 = std::chrono::steady_clock::now();
    std::vector<double> x(m);
    bool ok = true;
    for (int k = 0; k < K && ok; ++k) {
      status = umfpack_di_solve(UMFPACK_A, Ap.data(), Ai.data(), Ax.data(), x.data(), &rhs[size_t(k) * m], num, control,
                                info);
      ok = status == UMFPACK_OK;
      for (int v = 0; v < n && ok; ++v) {
        if (index[v] < 0) continue;
        const double val = x[index[v]];
        if (!std::isfinite(val) || val < -1e-6 || val > 1 + 1e-6) ok = false;
        out.p[size_t(v) * K + k] = std::clamp(val, 0.0, 1.0);
      }
    }
    umfpack_di_free_numeric(&num);
    if (!ok)
      throw SolverError(std::string(kWhere) +
                        ": Eq. 4 (literal weights): the propagation system is too ill-conditioned to solve "
                        "(probabilities outside [0, 1]); use the global weights");
    out.solve_seconds = seconds_since(t0);
    return out;
  }
};

LabelPropagator::LabelPropagator(const Topology& topo, int num_vertices, PropagationWeights weights,
                                 const PropagationOptions& options)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.options = options;
  s.n = num_vertices;
  if (num_vertices < 0 || topo.ring_offset.size() != size_t(num_vertices) + 1)
    throw InputError(kWhere, "topology", "does not match " + std::to_string(num_vertices) + " vertices");
  const size_t expected = weights.symmetric ? topo.edges.size() : topo.ring_vertex.size();
  const std::vector<double>& w = weights.symmetric ? weights.edge : weights.ring;
  if (w.size() != expected)
    throw InputError(kWhere, "weights", std::to_string(w.size()) + " values, expected " + std::to_string(expected));
  for (size_t e = 0; e < w.size(); ++e)
    if (!(std::isfinite(w[e]) && w[e] >= 0))
      throw InputError(kWhere, "weight " + std::to_string(e), "must be finite and >= 0, got " + std::to_string(w[e]));
  s.weights = std::move(weights);
  s.edges = topo.edges;
  s.ring_offset = topo.ring_offset;
  s.ring_vertex = topo.ring_vertex;
  s.ring_edge = topo.ring_edge;
  if (s.weights.symmetric && s.n > 0) s.analyze(), s.prepare_symmetric();
}

void LabelPropagator::set_weights(PropagationWeights weights) {
  Impl& s = *impl_;
  const size_t expected = weights.symmetric ? s.edges.size() : s.ring_vertex.size();
  const std::vector<double>& w = weights.symmetric ? weights.edge : weights.ring;
  if (w.size() != expected)
    throw InputError(kWhere, "weights", std::to_string(w.size()) + " values, expected " + std::to_string(expected));
  for (size_t e = 0; e < w.size(); ++e)
    if (!(std::isfinite(w[e]) && w[e] >= 0))
      throw InputError(kWhere, "weight " + std::to_string(e), "must be finite and >= 0, got " + std::to_string(w[e]));
  s.weights = std::move(weights);
  s.cache.clear();
  s.invalidate_base();
  if (s.weights.symmetric && s.n > 0) {
    if (!s.factor) s.analyze();
    s.prepare_symmetric();
  }
}

LabelPropagator::~LabelPropagator() = default;
LabelPropagator::LabelPropagator(LabelPropagator&&) noexcept = default;
LabelPropagator& LabelPropagator::operator=(LabelPropagator&&) noexcept = default;

const PropagationWeights& LabelPropagator::weights() const { return impl_->weights; }
double LabelPropagator::analyze_seconds() const { return impl_->analyze_seconds; }

std::vector<int> LabelPropagator::ordering() const {
  const Impl& s = *impl_;
  if (!s.factor) return {};
  const int* perm = static_cast<const int*>(s.factor->Perm);
  return std::vector<int>(perm, perm + s.n);
}

double LabelPropagator::prefactor() {
  Impl& s = *impl_;
  if (!s.weights.symmetric || s.n == 0 || !s.options.incremental) return 0;
  auto t0 = std::chrono::steady_clock::now();
  // One anchor per component with an edge: an SPD base system whose only label is a sentinel id
  // no caller uses, so that every later constraint set is an update of it (the anchor a removed
  // row, the scribbles added rows). Isolated vertices stay excluded, as in every solve.
  std::vector<char> anchored(s.num_components, 0);
  std::vector<int> anchors;
  for (int v = 0; v < s.n; ++v)
    if (!anchored[s.component[v]] && s.ring_offset[v + 1] > s.ring_offset[v]) {
      anchored[s.component[v]] = 1;
      anchors.push_back(v);
    }
  if (anchors.empty()) return 0;
  s.solve_symmetric(anchors, std::vector<int>(anchors.size(), 0), {kPrefactorLabelId});
  return seconds_since(t0);
}

double LabelPropagator::rebase() {
  Impl& s = *impl_;
  if (s.pending.ids.empty()) return 0;
  const auto t0 = std::chrono::steady_clock::now();
  Impl::Pending p = std::move(s.pending);
  s.pending = {};
  std::vector<double> X;
  s.factor_at(p.col_of, p.ids, p.identity, &X);
  return seconds_since(t0);
}

LabelProbabilities LabelPropagator::solve(const std::vector<int>& vertices, const std::vector<int>& labels,
                                          int num_labels) {
  if (num_labels < 0) throw InputError(kWhere, "constraints", "negative label count");
  std::vector<int> ids(num_labels);
  for (int k = 0; k < num_labels; ++k) ids[k] = k;
  return solve(vertices, labels, ids);
}

LabelProbabilities LabelPropagator::solve(const std::vector<int>& vertices, const std::vector<int>& labels,
                                          const std::vector<int>& label_ids) {
  Impl& s = *impl_;
  const int num_labels = static_cast<int>(label_ids.size());
  if (vertices.size() != labels.size())
    throw InputError(kWhere, "constraints", std::to_string(vertices.size()) + " vertices but " +
                                                std::to_string(labels.size()) + " labels");
  {
    std::vector<int> sorted_ids = label_ids;
    std::sort(sorted_ids.begin(), sorted_ids.end());
    if (std::adjacent_find(sorted_ids.begin(), sorted_ids.end()) != sorted_ids.end())
      throw InputError(kWhere, "constraints", "label ids are not unique");
  }
  std::vector<char> seen(s.n, 0);
  for (size_t q = 0; q < vertices.size(); ++q) {
    if (vertices[q] < 0 || vertices[q] >= s.n)
      throw InputError(kWhere, "constraint " + std::to_string(q), "vertex " + std::to_string(vertices[q]) + " out of range");
    if (labels[q] < 0 || labels[q] >= num_labels)
      throw InputError(kWhere, "constraint " + std::to_string(q),
                       "label " + std::to_string(labels[q]) + " not in 0.." + std::to_string(num_labels - 1));
    if (seen[vertices[q]]) throw InputError(kWhere, "constraint " + std::to_string(q), "vertex given twice");
    seen[vertices[q]] = 1;
  }
  // Same constraint set as a recent solve (e.g. a stroke removed again): reuse its result.
  std::vector<int> order(vertices.size());
  for (size_t q = 0; q < order.size(); ++q) order[q] = static_cast<int>(q);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return vertices[a] < vertices[b]; });
  std::vector<int> sv(order.size()), sl(order.size());
  for (size_t q = 0; q < order.size(); ++q) sv[q] = vertices[order[q]], sl[q] = labels[order[q]];
  for (auto it = s.cache.begin(); it != s.cache.end(); ++it)
    if (it->ids == label_ids && it->vertices == sv && it->labels == sl) {
      s.pending = {};
      LabelProbabilities r = it->result;
      r.factor_seconds = r.solve_seconds = 0;
      r.incremental = true;
      r.changed_rows = 0;
      return r;
    }
  LabelProbabilities r;
  if (s.n == 0) {
    r.num_labels = num_labels;
  } else if (s.weights.symmetric) {
    r = s.solve_symmetric(sv, sl, label_ids);
  } else {
    r = s.solve_literal(sv, sl, num_labels);
  }
  // Keep a few recent results (at most ~64 MB of them).
  const size_t bytes = r.p.size() * sizeof(double);
  s.cache.push_front({std::move(sv), std::move(sl), label_ids, r});
  while (s.cache.size() > 4 || (s.cache.size() > 1 && s.cache.size() * bytes > (size_t(64) << 20))) s.cache.pop_back();
  return r;
}

}  // namespace polychrome
