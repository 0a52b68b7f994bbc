// polychrome — Levin et al.'s constrained propagation system (Sec. 3.2; docs/algorithm.md).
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
// A0⁻¹ = P'L⁻ᵀL⁻¹P, every quantity that fixes λ and τ is an inner product of Z = L⁻¹P[E_S B Δy]
// (one column per added and per released vertex, K for Δy), a forward solve restricted to the
// elimination-tree ancestors of S ∪ N(R) ∪ supp Δy (a few supernodes), and a dense (|S|+|R|)²
// system; one full backward solve Lᵀ gives x (K − 1 columns, hand-written kernels for up to 8:
// numerics/supernodal). Cost: a stroke of 25 vertices ~ a twentieth of a refactorization. Every
// such solve is checked against the residual of the new system on the rows the update can
// have made inexact (the changed vertices and their one-rings) and against the maximum principle
// everywhere, and falls back to a refactorization if either fails.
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
#include <utility>


#include <Eigen/Dense>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>
#include <suitesparse/umfpack.h>

#include "../numerics/edge_scale.h"
#include "../numerics/metis_ordering.h"
#include "../numerics/sparse_cholesky.h"
#include "../numerics/supernodal.h"
#include "polychrome/error.h"

namespace polychrome {
namespace {

constexpr const char* kWhere = "propagation/label_propagation";

/// Symmetric weights below this fraction of the largest weight at either endpoint (or of the
/// median weight) count as 0: they would vanish beside the others in their rows' sums. The
/// components, and with them the system's definiteness, are those of the remaining edges.
/// propagation_weights() floors its weights far above it.
constexpr double kNegligibleWeight = 1e-8;
/// Rows per parallel task in the per-vertex loops.
constexpr int kGrain = 8192;
/// An incremental update gives up (refactorizes) when its forward solve would hold more than
/// this many doubles (128 MB)...
constexpr size_t kMaxUpdateValues = size_t(16) << 20;
/// ... and always runs when it costs fewer flops than this, whatever max_incremental_cost says.
constexpr double kMinUpdateFlops = 5e7;
/// Results kept for repeated constraint sets (undo), at most this many and this many bytes.
constexpr size_t kCachedResults = 4;
constexpr size_t kCacheBytes = size_t(64) << 20;
/// PropagationOptions::approximate_large_updates: the changes an approximate answer applies.
constexpr int kApproximateRows = 200;
/// An approximate answer's Gauss–Seidel relaxation: rings around the changed vertices, sweeps.
constexpr int kRelaxRings = 4;
constexpr int kRelaxSweeps = 30;
/// An update whose probabilities leave [0, 1] by more than this is refactorized instead.
constexpr double kUpdateRangeSlack = 1e-6;
/// Rounding allowed below 0 in a symmetric solve's probabilities (the maximum principle).
constexpr double kMaxPrincipleSlack = 1e-9;
/// Literal weights: UMFPACK's reciprocal condition number below this counts as singular, and
/// probabilities further than kLiteralSlack outside [0, 1] as a failed solve.
constexpr double kLiteralMinRcond = 1e-13;
constexpr double kLiteralSlack = 1e-6;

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

}  // namespace

struct LabelPropagator::Impl {
  Impl() = default;
  Impl(const Impl&) = delete;  // the references below point into graph
  Impl& operator=(const Impl&) = delete;
  PropagationOptions options;
  PropagationWeights weights;
  int n = 0;
  // The edges and one-rings of the mesh (copied: the propagator outlives nothing it does not own).
  Topology graph;
  const std::vector<std::array<int, 2>>& edges = graph.edges;
  const std::vector<int>& ring_offset = graph.ring_offset;
  const std::vector<int>& ring_vertex = graph.ring_vertex;
  const std::vector<int>& ring_edge = graph.ring_edge;
  std::vector<int> component;  // symmetric: components over edges with w > 0
  int num_components = 0;
  std::vector<double> degree;  // symmetric: Σ_j w_ij
  double analyze_seconds = 0;
  std::deque<CacheEntry> cache;

  // The system (symmetric weights): the full-size pattern, analyzed once.
  std::unique_ptr<numerics::SparseCholesky> system;
  std::vector<int> entry_edge;         // per entry of the pattern: the edge id, −1 on the diagonal
  bool factor_numeric = false;         // system holds the factorization of the base
  double factor_flops = 0;             // flops of one numeric factorization (from the analysis)
  std::vector<int> iperm;              // vertex → position in the factor's ordering
  numerics::Supernodes supernodes;
  // The base: what the factor was computed for, and its solution.
  std::vector<char> base_identity;  // identity rows (constrained or excluded)
  std::vector<int> base_label;      // label id per vertex, −1 when free or excluded
  std::vector<int> base_ids;        // label id of each column of base_x
  std::vector<double> base_x;       // #V × base_ids.size(), row-major, unclamped
  numerics::RowMatrix work_y;       // the updates' backward-solve workspace (kept: no page faults)

  /// Forgets the base solution; the factor's memory is kept for the next factorization.
  void invalidate_base() {
    pending = {};
    factor_numeric = false;
    base_x.clear();
    base_ids.clear();
    base_label.clear();
  }

  /// Negligible weights to 0, then degrees and components for symmetric weights. Every free row
  /// of a solve lies in a component (over the edges with w > 0) that holds a constrained vertex
  /// (the others are excluded), so the matrix is an irreducibly diagonally dominant M-matrix:
  /// positive definite, with no edge too weak beside its rows to hold in floating point.
  void prepare_symmetric() {
    numerics::drop_negligible(graph, weights.edge, kNegligibleWeight);
    const size_t ne = edges.size();
    degree.assign(n, 0.0);
    for (size_t e = 0; e < ne; ++e) degree[edges[e][0]] += weights.edge[e], degree[edges[e][1]] += weights.edge[e];
    component = connected_components(graph, weights.edge, &num_components);
  }

  /// The full-size pattern and its symbolic analysis (once: it depends on the mesh only).
  void analyze() {
    // Full-size pattern: column j holds the neighbours i < j (one-rings are sorted) and j.
    const size_t nnz = edges.size() + n;
    std::vector<int> col_start(n + 1), col_rows(nnz);
    entry_edge.resize(nnz);
    size_t p = 0;
    for (int j = 0; j < n; ++j) {
      col_start[j] = static_cast<int>(p);
      for (int r = ring_offset[j]; r < ring_offset[j + 1] && ring_vertex[r] < j; ++r)
        col_rows[p] = ring_vertex[r], entry_edge[p] = ring_edge[r], ++p;
      col_rows[p] = j, entry_edge[p] = -1, ++p;
    }
    col_start[n] = static_cast<int>(p);
    const auto t0 = std::chrono::steady_clock::now();
    numerics::Ordering order = numerics::Ordering::Auto;
    switch (options.ordering) {
      case FillOrdering::Auto: order = numerics::Ordering::Auto; break;
      case FillOrdering::Amd: order = numerics::Ordering::Amd; break;
      case FillOrdering::Metis: order = numerics::Ordering::Metis; break;
      case FillOrdering::Given: order = numerics::Ordering::Given; break;
      case FillOrdering::Suggested: order = numerics::Ordering::Suggested; break;
    }
    if (order == numerics::Ordering::Metis && n >= options.fast_metis_vertices) {
      options.permutation = numerics::metis_ordering(ring_offset, ring_vertex, numerics::MetisOrderingOptions::fast());
      order = numerics::Ordering::Suggested;
    }
    // The numeric factor's memory is allocated and touched here too, reused by every
    // refactorization.
    system = std::make_unique<numerics::SparseCholesky>(n, col_start, col_rows, order, options.permutation, kWhere);
    options.permutation = {};  // the factor keeps the order (ordering())
    factor_flops = system->factorization_flops();
    iperm = system->inverse_ordering();
    analyze_seconds = seconds_since(t0);
  }

  /// Values of the full-size matrix whose `identity` rows are identity rows and whose other
  /// rows are Laplacian rows without the couplings to identity rows (those go to the RHS).
  void fill_values(const std::vector<char>& identity) {
    const int* Ap = system->col_start();
    const int* Ai = system->col_rows();
    double* Ax = system->values();
    for (int j = 0; j < n; ++j)
      for (int p = Ap[j]; p < Ap[j + 1]; ++p) {
        const int i = Ai[p];
        if (entry_edge[p] < 0) Ax[p] = identity[j] ? 1.0 : degree[j];
        else Ax[p] = (identity[i] || identity[j]) ? 0.0 : -weights.edge[entry_edge[p]];
      }
  }

  /// Saved factor values for the next refactorization (prefactor from a cache), or null.
  PrefactorValues preset;

  void refactorize(const std::vector<char>& identity) {
    invalidate_base();
    fill_values(identity);
    const PrefactorValues saved = std::move(preset);
    preset = {};
    bool taken = false;
    if (saved.fill) taken = system->fill_factor_values(saved.count, saved.supernodes, saved.fill);
    else if (saved.values) taken = system->set_factor_values(saved.values, saved.count, saved.supernodes);
    if (!taken) system->factorize("the propagation matrix");
    supernodes.build(system->factor());
    base_identity = identity;
    factor_numeric = true;
  }

  /// X (#V × K, row-major) = A(base)⁻¹ B for the constraints col_of (target column per vertex).
  void full_solve(const std::vector<int>& col_of, int K, std::vector<double>* X) {
    std::vector<double> B(size_t(n) * K, 0.0), Xc(size_t(n) * K);
    for (int v = 0; v < n; ++v) {
      if (col_of[v] >= 0) {
        B[v + size_t(col_of[v]) * n] = 1.0;
        continue;
      }
      if (base_identity[v]) continue;
      for (int r = ring_offset[v]; r < ring_offset[v + 1]; ++r) {
        const int u = ring_vertex[r];
        if (col_of[u] >= 0) B[v + size_t(col_of[u]) * n] += weights.edge[ring_edge[r]];
      }
    }
    system->solve(B.data(), K, Xc.data());
    X->assign(size_t(n) * K, 0.0);
    for (int v = 0; v < n; ++v)
      for (int k = 0; k < K; ++k) (*X)[size_t(v) * K + k] = Xc[v + size_t(k) * n];
  }

  /// The new solution from the base factorization (see the top of the file); false when the
  /// change is too large, the excluded components differ, or the result fails its residual check.
  ///
  /// released_columns > 0 (an approximate answer): when more vertices are released than this,
  /// neighbouring released vertices are tied in groups (at most released_columns of them) that
  /// share one value per label: the new system's energy minimized over that subspace (a Galerkin
  /// solve — still a convex combination of the labels, rows summing to 1), exact everywhere but on
  /// and around the released vertices; its residual is not checked (the maximum principle is).
  bool solve_from_base(const std::vector<int>& col_of, const std::vector<int>& ids, const std::vector<char>& identity,
                       std::vector<double>* Xout, int* changed, bool* too_large = nullptr, int released_columns = 0) {
    if (too_large) *too_large = false;
    const int K = static_cast<int>(ids.size()), Kb = static_cast<int>(base_ids.size());
    if (K < 1) return false;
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
    const int nS = static_cast<int>(S.size()), nR = static_cast<int>(R.size());
    std::vector<int> idx(n, -1);  // position in S or in R
    for (int i = 0; i < nS; ++i) idx[S[i]] = i;
    for (int i = 0; i < nR; ++i) idx[R[i]] = i;
    auto in_R = [&](int j) { return col_of[j] < 0 && base_label[j] >= 0; };  // (j next to R: not excluded)
    // The unknowns τ of the released vertices: one each, or one per group (released_columns).
    std::vector<int> group_of(nR);
    for (int i = 0; i < nR; ++i) group_of[i] = i;
    const bool grouped = released_columns > 0 && nR > released_columns;
    const int nT = grouped ? group_released(R, idx, in_R, released_columns, &group_of) : nR;
    if (nT < 0 || nS + nT + static_cast<int>(Q.size()) > options.max_incremental_rows) {
      if (too_large) *too_large = true;
      return false;
    }
    auto free_both = [&](int j) { return !identity[j] && !base_identity[j]; };  // F0 \ S ∩ F1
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
    // Z = L⁻¹ P [E_S, B, Δy] on the reached supernodes; B's column r holds the couplings w_jr to
    // the free neighbours j of r (one column per released vertex, not one per neighbour).
    std::vector<std::vector<std::pair<int, double>>> cols;
    cols.reserve(nS + nT + K);
    for (int s : S) cols.push_back({{iperm[s], 1.0}});
    cols.resize(nS + nT);  // a group's column: the sum of its vertices' (PathSolve adds repeated rows)
    for (int i = 0; i < nR; ++i)
      for (int p = ring_offset[R[i]]; p < ring_offset[R[i] + 1]; ++p)
        if (free_both(ring_vertex[p])) cols[nS + group_of[i]].emplace_back(iperm[ring_vertex[p]], weights.edge[ring_edge[p]]);
    for (auto& c : dy) cols.push_back(std::move(c));
    numerics::PathSolve ps;
    // Refactorize instead when Z would take over 128 MB or the update would cost more than
    // max_incremental_cost factorizations' flops (measured break-even ≈ 4-5 at 200K vertices:
    // time ≈ 0.08 s + 0.11 s × ratio against 0.6 s for a refactorization); tiny updates always pass.
    const double max_flops = std::max(options.max_incremental_cost * factor_flops, kMinUpdateFlops);
    if (!ps.run(supernodes, cols, kMaxUpdateValues, max_flops)) {
      if (too_large) *too_large = true;
      return false;
    }
    std::vector<int> rows;
    Eigen::MatrixXd Z;
    ps.gather(supernodes, &rows, &Z);
    // G = Zᵀ Z, symmetric: one triangle (a rank update, half the flops of a product), mirrored.
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(Z.cols(), Z.cols());
    G.selfadjointView<Eigen::Upper>().rankUpdate(Z.transpose());
    G.triangularView<Eigen::StrictlyLower>() = G.transpose();
    // x0 at S, Bᵀ x0 at R, in target columns.
    auto x0 = [&](int v, int k) { return base_col[k] >= 0 ? base_x[size_t(v) * Kb + base_col[k]] : 0.0; };
    // The released rows (summed over each group: Pᵀ of them, P the grouping).
    Eigen::MatrixXd LR = Eigen::MatrixXd::Zero(nT, nT);    // Pᵀ (D_R − W_RR) P
    Eigen::MatrixXd WRc = Eigen::MatrixXd::Zero(nT, K);    // Pᵀ W_{R,C1} c1
    Eigen::MatrixXd BtX0 = Eigen::MatrixXd::Zero(nT, K);   // Pᵀ Bᵀ x0
    for (int i = 0; i < nR; ++i) {
      const int r = R[i], g = group_of[i];
      LR(g, g) += degree[r];
      for (int p = ring_offset[r]; p < ring_offset[r + 1]; ++p) {
        const int j = ring_vertex[p];
        const double w = weights.edge[ring_edge[p]];
        if (in_R(j)) LR(g, group_of[idx[j]]) -= w;
        else if (col_of[j] >= 0) WRc(g, col_of[j]) += w;
        else if (free_both(j))
          for (int k = 0; k < K; ++k) BtX0(g, k) += w * x0(j, k);
      }
    }
    const int d0 = nS + nT;  // first Δy column
    Eigen::MatrixXd M(nS + nT, nS + nT), rhs(nS + nT, K);
    M.topLeftCorner(nS, nS) = G.topLeftCorner(nS, nS);
    M.topRightCorner(nS, nT) = G.block(0, nS, nS, nT);
    M.bottomLeftCorner(nT, nS) = G.block(nS, 0, nT, nS);
    M.bottomRightCorner(nT, nT) = G.block(nS, nS, nT, nT) - LR;
    for (int i = 0; i < nS; ++i)
      for (int k = 0; k < K; ++k) rhs(i, k) = (col_of[S[i]] == k ? 1.0 : 0.0) - (x0(S[i], k) + G(i, d0 + k));
    rhs.bottomRows(nT) = -(WRc + BtX0 + G.block(nS, d0, nT, K));
    Eigen::MatrixXd sol = nS + nT > 0 ? Eigen::MatrixXd(M.fullPivLu().solve(rhs)) : Eigen::MatrixXd(0, K);
    if (!sol.allFinite()) return false;
    // V = Z (coefficients): Δy columns as they are, λ on S, τ on B.
    // Only K − 1 columns go through the triangular solves: the new solution's rows sum to 1 in
    // every component it covers (the constant vector satisfies the Laplacian rows and every
    // constraint row holds one indicator), so the last column is 1 minus the others.
    const int Kc = K - 1;
    Eigen::MatrixXd coef = Eigen::MatrixXd::Zero(nS + nT + K, Kc);
    coef.topRows(nS + nT) = sol.leftCols(Kc);
    coef.bottomRows(K).setIdentity();
    const Eigen::MatrixXd V = Z * coef;
    // Up to 8 columns, padded to 4 or 8 (zero columns stay zero): the backward solve's narrow kernels.
    numerics::RowMatrix& Y = work_y;
    Y.resize(n, Kc <= 8 ? (Kc + 3) / 4 * 4 : Kc);
    tbb::parallel_for(tbb::blocked_range<int>(0, n, kGrain), [&](const tbb::blocked_range<int>& range) {
      Y.middleRows(range.begin(), range.size()).setZero();
    });
    for (size_t u = 0; u < rows.size(); ++u) Y.row(rows[u]).head(Kc) = V.row(u);
    if (Kc > 0) numerics::backward_solve(supernodes, Y);
    std::vector<double>& X = *Xout;
    X.resize(size_t(n) * K);
    for (int i = 0; i < nR; ++i)  // + E_R τ
      for (int k = 0; k < Kc; ++k) Y(iperm[R[i]], k) += sol(nS + group_of[i], k);
    // Everywhere: finite probabilities within the maximum principle (a cheap guard, checked below).
    using Range = std::pair<double, double>;  // min and max over the free rows (NaN: -inf, +inf)
    const Range range = tbb::parallel_reduce(
        tbb::blocked_range<int>(0, n, kGrain), Range{INFINITY, -INFINITY},
        [&](const tbb::blocked_range<int>& rows_v, Range acc) {
          for (int v = rows_v.begin(); v != rows_v.end(); ++v) {
            double* xv = &X[size_t(v) * K];
            const double* yv = Kc > 0 ? &Y(iperm[v], 0) : nullptr;
            const double* bv = &base_x[size_t(v) * Kb];
            double sum = 0, lo = INFINITY, hi = -INFINITY;
            for (int k = 0; k < Kc; ++k) {
              xv[k] = (base_col[k] >= 0 ? bv[base_col[k]] : 0.0) + yv[k];
              sum += xv[k];
              lo = std::min(lo, xv[k]), hi = std::max(hi, xv[k]);
            }
            xv[Kc] = 1.0 - sum;
            if (identity[v]) continue;
            lo = std::min(lo, xv[Kc]), hi = std::max(hi, xv[Kc]);
            if (!std::isfinite(sum)) lo = -INFINITY, hi = INFINITY;
            acc.first = std::min(acc.first, lo), acc.second = std::max(acc.second, hi);
          }
          return acc;
        },
        [](Range a, Range b) { return Range{std::min(a.first, b.first), std::max(a.second, b.second)}; });
    if (!(range.first >= -kUpdateRangeSlack && range.second <= 1 + kUpdateRangeSlack)) return false;
    if (grouped) return true;
    // Residual of the new system (relative to the row's degree, on the K − 1 solved columns: the
    // last one's is minus their sum) on the rows it can be off: the free rows among the changed
    // vertices (S, R, Q) and their one-rings. Elsewhere a row of the new system is the base's row
    // (same couplings, same right-hand side up to Δy, which is exact), so its residual is that of
    // the triangular solves with the base's factor whatever λ and τ are — the rounding of a
    // from-scratch solve, which is not checked either. An inaccurate capacitance solution shows in
    // the checked rows: x_S ≠ c_S in the rows around S, τ in R and around it.
    std::vector<int> check;
    for (const std::vector<int>* set : {&S, &R, &Q})
      for (int v : *set) {
        check.push_back(v);
        check.insert(check.end(), ring_vertex.begin() + ring_offset[v], ring_vertex.begin() + ring_offset[v + 1]);
      }
    std::sort(check.begin(), check.end());
    check.erase(std::unique(check.begin(), check.end()), check.end());
    check.erase(std::remove_if(check.begin(), check.end(), [&](int v) { return identity[v] != 0; }), check.end());
    double worst = 0;
    std::vector<double> res(std::max(Kc, 1));
    for (int i : check) {
      for (int k = 0; k < Kc; ++k) res[k] = degree[i] * X[size_t(i) * K + k];
      for (int p = ring_offset[i]; p < ring_offset[i + 1]; ++p) {
        const int j = ring_vertex[p];
        const double w = weights.edge[ring_edge[p]];
        if (col_of[j] >= 0) {
          if (col_of[j] < Kc) res[col_of[j]] -= w;
        } else {
          const double* xj = &X[size_t(j) * K];
          for (int k = 0; k < Kc; ++k) res[k] -= w * xj[k];
        }
      }
      for (int k = 0; k < Kc; ++k) {
        const double rel = degree[i] > 0 ? std::abs(res[k]) / degree[i] : std::abs(res[k]);
        worst = std::isfinite(rel) ? std::max(worst, rel) : INFINITY;
      }
    }
    return worst <= options.incremental_tolerance;
  }

  /// An approximate answer (thinned constraints, tied released vertices) relaxed toward the exact
  /// one where it is furthest from it: Gauss–Seidel sweeps of the true new system's rows within
  /// kRelaxRings rings of the changed vertices, the values beyond them held. Each step makes a row
  /// a convex combination of its neighbours' (and constraints'), so rows stay in [0, 1] and sum to 1.
  void relax_near_changes(const std::vector<int>& col_of, const std::vector<int>& ids,
                          const std::vector<char>& identity, std::vector<double>* Xp) const {
    const int K = static_cast<int>(ids.size());
    std::vector<double>& X = *Xp;
    std::vector<int> ring(n, -1), rows;
    for (int v = 0; v < n; ++v) {
      const int c = col_of[v], b = base_label[v];
      if (identity[v] && c < 0) continue;  // excluded
      if ((c >= 0) != (b >= 0) || (c >= 0 && ids[c] != b)) ring[v] = 0, rows.push_back(v);  // S, R, Q
    }
    for (size_t h = 0; h < rows.size(); ++h) {
      const int v = rows[h];
      if (ring[v] >= kRelaxRings) continue;
      for (int p = ring_offset[v]; p < ring_offset[v + 1]; ++p)
        if (ring[ring_vertex[p]] < 0) ring[ring_vertex[p]] = ring[v] + 1, rows.push_back(ring_vertex[p]);
    }
    rows.erase(std::remove_if(rows.begin(), rows.end(), [&](int v) { return identity[v] != 0; }), rows.end());
    std::vector<double> acc(K);
    for (int sweep = 0; sweep < kRelaxSweeps; ++sweep)
      for (int i : rows) {
        std::fill(acc.begin(), acc.end(), 0.0);
        for (int p = ring_offset[i]; p < ring_offset[i + 1]; ++p) {
          const int j = ring_vertex[p];
          const double w = weights.edge[ring_edge[p]];
          if (col_of[j] >= 0) acc[col_of[j]] += w;
          else
            for (int k = 0; k < K; ++k) acc[k] += w * X[size_t(j) * K + k];
        }
        if (degree[i] > 0)
          for (int k = 0; k < K; ++k) X[size_t(i) * K + k] = acc[k] / degree[i];
      }
  }

  /// Ties the released vertices R into at most `budget` groups of neighbours (breadth-first along
  /// R's own edges, the same size each, grown until they fit): group_of[i] is R[i]'s group.
  /// Returns the group count, or −1 when R has more than `budget` connected pieces.
  template <class InR>
  int group_released(const std::vector<int>& R, const std::vector<int>& idx, const InR& in_R, int budget,
                     std::vector<int>* group_of) const {
    const int nR = static_cast<int>(R.size());
    std::vector<int> queue;
    for (int size = (nR + budget - 1) / budget;; size += std::max(1, size / 4)) {
      group_of->assign(nR, -1);
      int groups = 0, largest = 0;
      for (int i = 0; i < nR && groups <= budget; ++i) {
        if ((*group_of)[i] >= 0) continue;
        queue.assign(1, i);
        (*group_of)[i] = groups;
        for (size_t h = 0; h < queue.size() && static_cast<int>(queue.size()) < size; ++h)
          for (int p = ring_offset[R[queue[h]]]; p < ring_offset[R[queue[h]] + 1]; ++p) {
            const int j = ring_vertex[p];
            if (!in_R(j) || (*group_of)[idx[j]] >= 0 || static_cast<int>(queue.size()) >= size) continue;
            (*group_of)[idx[j]] = groups;
            queue.push_back(idx[j]);
          }
        largest = std::max(largest, static_cast<int>(queue.size()));
        ++groups;
      }
      if (groups <= budget) return groups;
      if (largest < size) return -1;  // no group reached its size: the pieces themselves are too many
    }
  }

  /// A change too large for an update, made small: of the newly constrained (and relabeled)
  /// vertices only a spread-out subset is applied (per label, no two within r rings of each other,
  /// r doubling until they fit); the others keep the base's state (free, or their base label).
  /// Released constraints (R) are all applied, tied in at most *released_columns groups
  /// (solve_from_base). Both share kApproximateRows columns, the released ones up to half of them
  /// when both need more. False when the changes that must be applied exceed the budget.
  bool thin_change(std::vector<int>* col_of, std::vector<char>* identity, const std::vector<int>& ids,
                   int* released_columns) const {
    const int K = static_cast<int>(ids.size());
    auto target_col = [&](int id) {
      for (int k = 0; k < K; ++k)
        if (ids[k] == id) return k;
      return -1;
    };
    std::vector<int> candidates;  // S, and Q whose base label is still a column
    int kept = 0, released = 0;   // changes that must be applied: relabels from a vanished label, R
    for (int v = 0; v < n; ++v) {
      const int c1 = (*col_of)[v], b = base_label[v];
      if (c1 >= 0 && b < 0) candidates.push_back(v);
      else if (c1 >= 0 && ids[c1] != b) (target_col(b) >= 0 ? candidates.push_back(v) : void(++kept));
      else if (c1 < 0 && b >= 0 && !(*identity)[v]) ++released;
    }
    const int rest = kApproximateRows - kept - static_cast<int>(candidates.size());
    *released_columns = std::min(released, std::max(kApproximateRows / 2, rest));
    const int budget = kApproximateRows - kept - *released_columns;
    if (budget < 0 || (budget < 1 && !candidates.empty())) return false;
    // All of them fit beside grouped released vertices: apply them (without a grouping the change
    // was too costly as it is, and is thinned below).
    if (released > *released_columns && static_cast<int>(candidates.size()) <= budget) return true;
    std::vector<int> picked, stamp(n, -1), queue;
    std::vector<int> blocked(n, -1);  // label column that blocks this vertex, for the current radius
    for (int radius = 1; radius <= (1 << 12); radius *= 2) {
      picked.clear();
      std::fill(blocked.begin(), blocked.end(), -1);
      std::fill(stamp.begin(), stamp.end(), -1);
      for (int v : candidates) {
        const int k = (*col_of)[v];
        if (blocked[v] == k) continue;
        picked.push_back(v);
        if (static_cast<int>(picked.size()) > budget) break;
        // Block the vertices of the same label within `radius` rings (BFS).
        queue.assign(1, v);
        stamp[v] = v;
        for (size_t head = 0, depth = 0; head < queue.size() && depth < size_t(radius); ++depth) {
          const size_t end = queue.size();
          for (; head < end; ++head) {
            const int u = queue[head];
            for (int r = ring_offset[u]; r < ring_offset[u + 1]; ++r) {
              const int w = ring_vertex[r];
              if (stamp[w] != v) stamp[w] = v, queue.push_back(w);
            }
          }
        }
        for (size_t q = 0; q < queue.size(); ++q)
          if ((*col_of)[queue[q]] == k) blocked[queue[q]] = k;
      }
      if (static_cast<int>(picked.size()) <= budget) break;
    }
    if (static_cast<int>(picked.size()) > budget) return false;
    std::vector<char> keep(n, 0);
    for (int v : picked) keep[v] = 1;
    for (int v : candidates) {
      if (keep[v]) continue;
      const int b = base_label[v];
      if (b < 0) (*col_of)[v] = -1, (*identity)[v] = 0;
      else (*col_of)[v] = target_col(b);
    }
    return true;
  }

  /// The constraints of the last solve when it was an update or an approximate answer (what
  /// rebase() factorizes); for an approximate answer also what the exact result is cached under.
  struct Pending {
    std::vector<int> col_of, ids;
    std::vector<char> identity;
    bool approximate = false;
    std::vector<int> vertices, labels;  // sorted by vertex: the cache key
    std::vector<char> colored;
    int uncolored = 0;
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

  /// out.p from a solution X (#V × K, unclamped): constrained rows exact indicators, the others
  /// clamped to [0, 1]; rows of uncolored vertices 0.
  void probabilities(const std::vector<int>& col_of, int K, const std::vector<double>& X, LabelProbabilities* out) const {
    out->p.assign(size_t(n) * K, 0.0);
    const double min_p = tbb::parallel_reduce(
        tbb::blocked_range<int>(0, n, kGrain), 0.0,
        [&](const tbb::blocked_range<int>& range, double acc) {
          for (int v = range.begin(); v != range.end(); ++v) {
            if (!out->colored[v]) continue;
            double* row = &out->p[size_t(v) * K];
            if (col_of[v] >= 0) {
              row[col_of[v]] = 1.0;  // exact, whatever the rounding
              continue;
            }
            for (int k = 0; k < K; ++k) {
              const double x = X[size_t(v) * K + k];
              acc = std::isfinite(x) ? std::min(acc, x) : -INFINITY;
              row[k] = std::clamp(x, 0.0, 1.0);
            }
          }
          return acc;
        },
        [](double a, double b) { return std::min(a, b); });
    if (!std::isfinite(min_p)) throw SolverError(std::string(kWhere) + ": the solve produced non-finite values");
    // The maximum principle: P is a convex combination (up to rounding).
    assert(min_p >= -kMaxPrincipleSlack);
    (void)min_p;
  }

  /// Keeps a result for repeated constraint sets (a few recent ones).
  void remember(std::vector<int> sv, std::vector<int> sl, const std::vector<int>& ids, const LabelProbabilities& r) {
    const size_t bytes = r.p.size() * sizeof(double);
    cache.push_front({std::move(sv), std::move(sl), ids, r});
    while (cache.size() > kCachedResults || (cache.size() > 1 && cache.size() * bytes > kCacheBytes)) cache.pop_back();
  }

  /// The rows of a constraint set: col_of (#V: the label a vertex is fixed to, −1 free) and
  /// identity (#V: fixed, or in a component without any scribble: such components are excluded,
  /// uncolored in `out`, whose num_labels, colored and uncolored are set here).
  void constraint_rows(const std::vector<int>& vertices, const std::vector<int>& labels, int K,
                       std::vector<int>* col_of, std::vector<char>* identity, LabelProbabilities* out) const {
    out->num_labels = K;
    col_of->assign(n, -1);
    for (size_t q = 0; q < vertices.size(); ++q) (*col_of)[vertices[q]] = labels[q];
    std::vector<char> has_scribble(num_components, 0);
    for (int v : vertices) has_scribble[component[v]] = 1;
    identity->assign(n, 0);
    out->colored.assign(n, 1);
    for (int v = 0; v < n; ++v) {
      if (!has_scribble[component[v]]) (*identity)[v] = 1, out->colored[v] = 0, ++out->uncolored;
      if ((*col_of)[v] >= 0) (*identity)[v] = 1;
    }
  }

  LabelProbabilities solve_symmetric(const std::vector<int>& vertices, const std::vector<int>& labels,
                                     const std::vector<int>& ids) {
    const int K = static_cast<int>(ids.size());
    LabelProbabilities out;
    std::vector<int> col_of;
    std::vector<char> identity;
    constraint_rows(vertices, labels, K, &col_of, &identity, &out);
    auto t0 = std::chrono::steady_clock::now();
    std::vector<double> X;
    bool done = false;
    if (factor_numeric && options.incremental && !base_label.empty()) {
      bool too_large = false;
      done = solve_from_base(col_of, ids, identity, &X, &out.changed_rows, &too_large);
      out.incremental = done;
      // Too large for an update: an approximate answer now (a thinned change), the exact one
      // from rebase() (a refactorization, in idle time) — never a refactorization here.
      if (!done && too_large && options.approximate_large_updates) {
        std::vector<int> col_a = col_of;
        std::vector<char> identity_a = identity;
        int changed_a = 0, released_columns = 0;
        if (thin_change(&col_a, &identity_a, ids, &released_columns) &&
            solve_from_base(col_a, ids, identity_a, &X, &changed_a, nullptr, released_columns)) {
          out.incremental = out.approximate = done = true;
          relax_near_changes(col_of, ids, identity, &X);
        }
      }
    }
    if (done) {
      pending = {};  // rebase() can make it the base
      pending.col_of = col_of, pending.ids = ids, pending.identity = identity;
      if (out.approximate) {
        pending.approximate = true;
        pending.vertices = vertices, pending.labels = labels;
        pending.colored = out.colored, pending.uncolored = out.uncolored;
      }
    } else {
      pending = {};
      out.factor_seconds = factor_at(col_of, ids, identity, &X);
      t0 = std::chrono::steady_clock::now();
      out.changed_rows = n;
    }
    out.solve_seconds = seconds_since(t0);
    probabilities(col_of, K, X, &out);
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
    if (status != UMFPACK_OK || !(rcond > kLiteralMinRcond)) {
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
        if (!std::isfinite(val) || val < -kLiteralSlack || val > 1 + kLiteralSlack) ok = false;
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
  s.graph.edges = topo.edges;
  s.graph.ring_offset = topo.ring_offset;
  s.graph.ring_vertex = topo.ring_vertex;
  s.graph.ring_edge = topo.ring_edge;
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
    if (!s.system) s.analyze();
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
  if (!s.system) return {};
  return s.system->ordering();
}

double LabelPropagator::prefactor(const PrefactorValues& saved) {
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
  s.preset = saved;
  s.solve_symmetric(anchors, std::vector<int>(anchors.size(), 0), {kPrefactorLabelId});
  s.preset = {};
  return seconds_since(t0);
}

PrefactorValues LabelPropagator::prefactor_values() const {
  const Impl& s = *impl_;
  if (!s.system || !s.factor_numeric || s.base_ids.size() != 1 || s.base_ids[0] != kPrefactorLabelId) return {};
  return {s.system->factor_values(), s.system->factor_size(), s.system->num_supernodes(), {}};
}



double LabelPropagator::rebase() {
  Impl& s = *impl_;
  if (s.pending.ids.empty()) return 0;
  const auto t0 = std::chrono::steady_clock::now();
  Impl::Pending p = std::move(s.pending);
  s.pending = {};
  std::vector<double> X;
  const double factor_seconds = s.factor_at(p.col_of, p.ids, p.identity, &X);
  if (p.approximate) {  // the exact result of the last (approximate) solve: its next solve() reads it
    LabelProbabilities r;
    r.num_labels = static_cast<int>(p.ids.size());
    r.colored = std::move(p.colored);
    r.uncolored = p.uncolored;
    r.changed_rows = s.n;
    r.factor_seconds = factor_seconds;
    s.probabilities(p.col_of, r.num_labels, X, &r);
    r.solve_seconds = seconds_since(t0) - factor_seconds;
    s.remember(std::move(p.vertices), std::move(p.labels), p.ids, r);
  }
  return seconds_since(t0);
}

bool LabelPropagator::exact_pending() const { return impl_->pending.approximate; }

LabelProbabilities LabelPropagator::solve(const std::vector<int>& vertices, const std::vector<int>& labels,
                                          int num_labels) {
  if (num_labels < 0) throw InputError(kWhere, "constraints", "negative label count");
  std::vector<int> ids(num_labels);
  for (int k = 0; k < num_labels; ++k) ids[k] = k;
  return solve(vertices, labels, ids);
}

namespace {

/// solve()'s checks of a constraint set: sizes, unique label ids, vertex ids and labels in range,
/// no vertex given twice. Returns the constraints sorted by vertex (the cache's key).
std::pair<std::vector<int>, std::vector<int>> checked_constraints(int n, const std::vector<int>& vertices,
                                                                  const std::vector<int>& labels,
                                                                  const std::vector<int>& label_ids) {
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
  std::vector<char> seen(n, 0);
  for (size_t q = 0; q < vertices.size(); ++q) {
    if (vertices[q] < 0 || vertices[q] >= n)
      throw InputError(kWhere, "constraint " + std::to_string(q), "vertex " + std::to_string(vertices[q]) + " out of range");
    if (labels[q] < 0 || labels[q] >= num_labels)
      throw InputError(kWhere, "constraint " + std::to_string(q),
                       "label " + std::to_string(labels[q]) + " not in 0.." + std::to_string(num_labels - 1));
    if (seen[vertices[q]]) throw InputError(kWhere, "constraint " + std::to_string(q), "vertex given twice");
    seen[vertices[q]] = 1;
  }
  std::vector<int> order(vertices.size());
  for (size_t q = 0; q < order.size(); ++q) order[q] = static_cast<int>(q);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return vertices[a] < vertices[b]; });
  std::vector<int> sv(order.size()), sl(order.size());
  for (size_t q = 0; q < order.size(); ++q) sv[q] = vertices[order[q]], sl[q] = labels[order[q]];
  return {std::move(sv), std::move(sl)};
}

}  // namespace

bool LabelPropagator::solve_update(const std::vector<int>& vertices, const std::vector<int>& labels,
                                   const std::vector<int>& label_ids, LabelProbabilities* out) {
  Impl& s = *impl_;
  auto [sv, sl] = checked_constraints(s.n, vertices, labels, label_ids);
  const int K = static_cast<int>(label_ids.size());
  for (const CacheEntry& c : s.cache)
    if (c.ids == label_ids && c.vertices == sv && c.labels == sl) {
      *out = c.result;
      out->factor_seconds = out->solve_seconds = 0;
      out->incremental = true;
      out->changed_rows = 0;
      return true;
    }
  if (s.n == 0 || !s.weights.symmetric || !s.options.incremental || !s.factor_numeric || s.base_label.empty() || K < 1)
    return false;
  // As solve_symmetric, without touching the base, `pending` or the cache.
  LabelProbabilities r;
  std::vector<int> col_of;
  std::vector<char> identity;
  s.constraint_rows(sv, sl, K, &col_of, &identity, &r);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<double> X;
  if (!s.solve_from_base(col_of, label_ids, identity, &X, &r.changed_rows)) return false;
  r.incremental = true;
  r.solve_seconds = seconds_since(t0);
  s.probabilities(col_of, K, X, &r);
  *out = std::move(r);
  return true;
}

LabelProbabilities LabelPropagator::solve(const std::vector<int>& vertices, const std::vector<int>& labels,
                                          const std::vector<int>& label_ids) {
  Impl& s = *impl_;
  const int num_labels = static_cast<int>(label_ids.size());
  auto [sv, sl] = checked_constraints(s.n, vertices, labels, label_ids);
  // Same constraint set as a recent solve (e.g. a stroke removed again): reuse its result.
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
  // Keep a few recent results (not approximate ones: rebase() caches the exact one).
  if (!r.approximate) s.remember(std::move(sv), std::move(sl), label_ids, r);
  return r;
}

}  // namespace polychrome
