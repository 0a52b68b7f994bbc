// polychrome — Levin et al.'s constrained propagation system (Sec. 3.2, algorithm notes §5).
#include "polychrome/propagation/label_propagation.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <string>

#include <suitesparse/cholmod.h>
#include <suitesparse/umfpack.h>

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
  std::vector<int> vertices, labels;
  int num_labels = 0;
  LabelProbabilities result;
};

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
  cholmod_factor* symbolic = nullptr;  // the analysis, never factorized
  cholmod_factor* factor = nullptr;    // numeric factor of the matrix for factor_identity
  std::vector<char> factor_identity;   // rows that are identity rows in `factor`
  std::vector<int> iperm;              // vertex → position in the factor's ordering

  ~Impl() {
    if (cholmod_started) {
      if (factor) cholmod_free_factor(&factor, &cc);
      if (symbolic) cholmod_free_factor(&symbolic, &cc);
      if (A) cholmod_free_sparse(&A, &cc);
      cholmod_finish(&cc);
    }
  }

  void check_cholmod(const char* what) {
    if (cc.status < CHOLMOD_OK)
      throw SolverError(std::string(kWhere) + ": " + what + " failed (CHOLMOD status " + std::to_string(cc.status) + ")");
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
    // Full-size pattern: column j holds the neighbours i < j (one-rings are sorted) and j.
    cholmod_start(&cc);
    cholmod_started = true;
    cc.supernodal = CHOLMOD_SUPERNODAL;
    cc.final_ll = false;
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
    symbolic = options.ordering == FillOrdering::Given
                   ? cholmod_analyze_p(A, const_cast<int*>(options.permutation.data()), nullptr, 0, &cc)
                   : cholmod_analyze(A, &cc);
    check_cholmod("the symbolic analysis");
    analyze_seconds = seconds_since(t0);
    iperm.resize(n);
    const int* perm = static_cast<const int*>(symbolic->Perm);
    for (int k = 0; k < n; ++k) iperm[perm[k]] = k;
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
    fill_values(identity);
    if (factor) cholmod_free_factor(&factor, &cc);
    factor = cholmod_copy_factor(symbolic, &cc);
    check_cholmod("copying the analysis");
    cholmod_factorize(A, factor, &cc);
    check_cholmod("the Cholesky factorization");
    if (cc.status == CHOLMOD_NOT_POSDEF)
      throw SolverError(std::string(kWhere) + ": the propagation matrix is not positive definite (column " +
                        std::to_string(factor->minor) + ")");
    factor_identity = identity;
  }

  /// Updates `factor` from factor_identity to `identity` row by row; returns the rows changed.
  int update(const std::vector<char>& identity) {
    if (factor->is_super) {
      // rowdel / rowadd need a simplicial LDLᵀ factor.
      cholmod_change_factor(CHOLMOD_REAL, /*to_ll*/ false, /*to_super*/ false, /*to_packed*/ false,
                            /*to_monotonic*/ true, factor, &cc);
      check_cholmod("converting the factor to simplicial LDL'");
    }
    int changed = 0;
    // 1. New identity rows (newly constrained vertices): delete their rows.
    for (int v = 0; v < n; ++v)
      if (identity[v] && !factor_identity[v]) {
        cholmod_rowdel(iperm[v], nullptr, factor, &cc);
        check_cholmod("deleting a row of the factor");
        factor_identity[v] = 1;
        ++changed;
      }
    // 2. Rows that become free again: add them back, coupled to the rows already free.
    cholmod_sparse* R = cholmod_allocate_sparse(n, 1, 64, true, true, 0, CHOLMOD_REAL, &cc);
    check_cholmod("allocating a row");
    std::vector<std::pair<int, double>> col;
    for (int v = 0; v < n; ++v)
      if (!identity[v] && factor_identity[v]) {
        col.clear();
        for (int r = ring_offset[v]; r < ring_offset[v + 1]; ++r) {
          const int u = ring_vertex[r];
          if (!factor_identity[u]) col.emplace_back(iperm[u], -weights.edge[ring_edge[r]]);
        }
        col.emplace_back(iperm[v], degree[v]);
        std::sort(col.begin(), col.end());
        if (R->nzmax < col.size()) cholmod_reallocate_sparse(col.size(), R, &cc);
        int* Rp = static_cast<int*>(R->p);
        int* Ri = static_cast<int*>(R->i);
        double* Rx = static_cast<double*>(R->x);
        Rp[0] = 0;
        Rp[1] = static_cast<int>(col.size());
        for (size_t q = 0; q < col.size(); ++q) Ri[q] = col[q].first, Rx[q] = col[q].second;
        cholmod_rowadd(iperm[v], R, factor, &cc);
        if (cc.status < CHOLMOD_OK) cholmod_free_sparse(&R, &cc);
        check_cholmod("adding a row to the factor");
        factor_identity[v] = 0;
        ++changed;
      }
    cholmod_free_sparse(&R, &cc);
    return changed;
  }

  LabelProbabilities solve_symmetric(const std::vector<int>& vertices, const std::vector<int>& labels, int K) {
    LabelProbabilities out;
    out.num_labels = K;
    std::vector<int> label_of(n, -1);
    for (size_t q = 0; q < vertices.size(); ++q) label_of[vertices[q]] = labels[q];
    // Components without any scribble are excluded: identity rows, uncolored.
    std::vector<char> has_scribble(num_components, 0);
    for (int v : vertices) has_scribble[component[v]] = 1;
    std::vector<char> identity(n, 0);
    out.colored.assign(n, 1);
    for (int v = 0; v < n; ++v) {
      if (!has_scribble[component[v]]) identity[v] = 1, out.colored[v] = 0, ++out.uncolored;
      if (label_of[v] >= 0) identity[v] = 1;
    }
    auto t0 = std::chrono::steady_clock::now();
    int diff = 0;
    if (factor)
      for (int v = 0; v < n; ++v) diff += identity[v] != factor_identity[v];
    if (factor && options.incremental && diff <= options.max_incremental_rows) {
      out.changed_rows = update(identity);
      out.incremental = true;
    } else {
      refactorize(identity);
      out.changed_rows = n;
    }
    out.factor_seconds = seconds_since(t0);
    // Right-hand sides: indicator rows for the constraints, Σ_{j constrained} w_ij e_label(j)
    // for free rows (the couplings moved out of the matrix).
    t0 = std::chrono::steady_clock::now();
    cholmod_dense* B = cholmod_zeros(n, K, CHOLMOD_REAL, &cc);
    check_cholmod("allocating the right-hand sides");
    double* Bx = static_cast<double*>(B->x);
    for (int v = 0; v < n; ++v) {
      if (label_of[v] >= 0) {
        Bx[v + size_t(label_of[v]) * n] = 1.0;
        continue;
      }
      if (identity[v]) continue;
      for (int r = ring_offset[v]; r < ring_offset[v + 1]; ++r) {
        const int u = ring_vertex[r];
        if (label_of[u] >= 0) Bx[v + size_t(label_of[u]) * n] += weights.edge[ring_edge[r]];
      }
    }
    cholmod_dense* X = cholmod_solve(CHOLMOD_A, factor, B, &cc);
    cholmod_free_dense(&B, &cc);
    check_cholmod("the triangular solves");
    const double* Xx = static_cast<const double*>(X->x);
    out.p.assign(size_t(n) * K, 0.0);
    double min_p = 0;
    bool finite = true;
    for (int v = 0; v < n; ++v) {
      if (!out.colored[v]) continue;
      double* row = &out.p[size_t(v) * K];
      if (label_of[v] >= 0) {
        row[label_of[v]] = 1.0;  // exact, whatever the rounding of the identity row
        continue;
      }
      for (int k = 0; k < K; ++k) {
        const double x = Xx[v + size_t(k) * n];
        finite &= std::isfinite(x);
        min_p = std::min(min_p, x);
        row[k] = std::clamp(x, 0.0, 1.0);
      }
    }
    cholmod_free_dense(&X, &cc);
    if (!finite) throw SolverError(std::string(kWhere) + ": the solve produced non-finite values");
    // The maximum principle: P is a convex combination (up to rounding).
    assert(min_p >= -1e-9);
    (void)min_p;
    out.solve_seconds = seconds_since(t0);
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
  if (s.cholmod_started && s.factor) cholmod_free_factor(&s.factor, &s.cc);
  if (s.weights.symmetric && s.n > 0) {
    if (!s.symbolic) s.analyze();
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
  if (!s.symbolic) return {};
  const int* perm = static_cast<const int*>(s.symbolic->Perm);
  return std::vector<int>(perm, perm + s.n);
}

LabelProbabilities LabelPropagator::solve(const std::vector<int>& vertices, const std::vector<int>& labels,
                                          int num_labels) {
  Impl& s = *impl_;
  if (vertices.size() != labels.size())
    throw InputError(kWhere, "constraints", std::to_string(vertices.size()) + " vertices but " +
                                                std::to_string(labels.size()) + " labels");
  if (num_labels < 0) throw InputError(kWhere, "constraints", "negative label count");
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
    if (it->num_labels == num_labels && it->vertices == sv && it->labels == sl) {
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
    r = s.solve_symmetric(sv, sl, num_labels);
  } else {
    r = s.solve_literal(sv, sl, num_labels);
  }
  s.cache.push_front({std::move(sv), std::move(sl), num_labels, r});
  if (s.cache.size() > 4) s.cache.pop_back();
  return r;
}

}  // namespace polychrome
