// Sec. 4.2. The linear system keeps the pattern of the whole cotangent Laplacian for every valley
// set: a fixed vertex's row and column become those of the identity (its value moves to the
// right-hand side), so the symbolic analysis is done once per mesh and each new valley set
// (hand-drawn feature lines) costs one numeric factorization (numerics/sparse_cholesky, with,
// when given, the propagation system's fill-reducing order: same pattern).
#include "polychrome/field/feature_line_field.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include "../geometry/checks.h"
#include "../numerics/edge_scale.h"
#include "../numerics/sparse_cholesky.h"
#include "../numerics/supernodal.h"
#include "polychrome/error.h"
#include "polychrome/geometry/cotan_laplacian.h"

namespace polychrome {

namespace {

constexpr const char* kWhere = "field/feature_line_field";
/// Cotangent weights whose magnitude is below this fraction of the largest at either endpoint (or
/// of the median) count as 0: they would vanish beside the others in their rows' sums. The
/// components, and with them the system's definiteness, are those of the remaining edges.
constexpr double kNegligibleWeight = 1e-8;
/// A surrounding face's direction is dropped when its length is below this fraction of |q − a|
/// (q on the marked edge's line), and a vertex's summed direction when below kMinDirection.
constexpr double kCollinear = 1e-12;
constexpr double kMinDirection = 1e-12;
/// An update from the base factorization takes at most this many newly fixed vertices and
/// neighbours of released ones (a hand-drawn line at 400K faces: ~100-300) and a forward solve
/// of at most this many doubles.
constexpr int kMaxUpdateRows = 1500;
constexpr size_t kMaxUpdateValues = size_t(16) << 20;
/// An update is accepted when every free row's residual, relative to its diagonal, is below this.
constexpr double kUpdateTolerance = 1e-9;

}  // namespace

struct FeatureLineFieldSolver::Impl {
  const Mesh* mesh;
  const Topology* topo;
  FieldOptions options;
  std::vector<double> weights;             // #E cotangent weights (clamped if asked; negligible ones 0)
  Eigen::SparseMatrix<double> L;           // full Laplacian, its pattern reused for every system
  std::unique_ptr<numerics::SparseCholesky> system;  // the upper triangle of L's pattern, analyzed
  std::vector<int> source;                 // per entry of the system: its index in L's storage
  // The base: the constraints the factor holds (the last global solve) and their values.
  bool has_base = false;
  std::vector<char> base_constrained;
  Eigen::MatrixXd base_values;  // #V × 3, the fixed values (0 elsewhere)
  numerics::Supernodes supernodes;

  /// B = −L_fc X_c on free rows, X_c on constrained ones (X: values on `constrained`, the rest
  /// ignored).
  Eigen::MatrixXd rhs(const std::vector<char>& constrained, const Eigen::MatrixXd& X) const {
    const int nv = static_cast<int>(constrained.size());
    Eigen::MatrixXd B = Eigen::MatrixXd::Zero(nv, 3);
    const int* outer = L.outerIndexPtr();
    const int* inner = L.innerIndexPtr();
    const double* val = L.valuePtr();
    for (int j = 0; j < nv; ++j) {
      if (!constrained[j]) continue;
      for (int k = outer[j]; k < outer[j + 1]; ++k) {
        const int i = inner[k];
        if (i != j && !constrained[i]) B.row(i) -= val[k] * X.row(j);
      }
    }
    for (int v = 0; v < nv; ++v)
      if (constrained[v]) B.row(v) = X.row(v);
    return B;
  }

  /// A = L with constrained rows/columns replaced by the identity, factorized (the new base), F = A⁻¹ B.
  Eigen::MatrixXd global(const std::vector<char>& constrained, const Eigen::MatrixXd& X) {
    const int nv = static_cast<int>(constrained.size());
    has_base = false;
    const Eigen::MatrixXd B = rhs(constrained, X);
    {
      // The system's upper triangle from L's values (explicit zeros keep the pattern), without a
      // copy of L (270 MB at 6.4M faces).
      const double* val = L.valuePtr();
      const int* col_start = system->col_start();
      const int* col_rows = system->col_rows();
      double* Ax = system->values();
      for (int j = 0; j < nv; ++j)
        for (int p = col_start[j]; p < col_start[j + 1]; ++p) {
          const int i = col_rows[p];
          double v = val[source[p]];
          if (i == j) {
            if (constrained[j]) v = 1.0;
          } else if (constrained[i] || constrained[j]) {
            v = 0.0;
          }
          Ax[p] = v;
        }
    }
    system->factorize("the Laplace system of the feature-line field");
    supernodes.build(system->factor());
    Eigen::MatrixXd F(nv, 3);
    system->solve(B.data(), 3, F.data());
    base_constrained = constrained;
    base_values = X;
    for (int v = 0; v < nv; ++v)
      if (!constrained[v]) base_values.row(v).setZero();
    has_base = true;
    return F;
  }

  /// F from the base factorization (A0, constraint set C0) for the constraint set C1 (label_
  /// propagation.cpp's capacitance update, with w_ij = −L_ij): S = C1 \ C0 become free sources λ
  /// with F_S = X_S, R = C0 \ C1 identity rows with values τ that make their Laplacian rows hold,
  /// N = the free neighbours of R. With x̃ = A0⁻¹ y (the base's pattern, the new values on C0 ∩ C1,
  /// 0 on R), F = x̃ + A0⁻¹ (E_S λ + E_N B_N τ) + E_R τ, where (λ, τ) solve an (|S|+|R|)² system
  /// built from G = Zᵀ Z, Z = L⁻¹ P [E_S E_N] on the elimination-tree paths of S ∪ N: exact, no
  /// refactorization. False (nothing done) without a base or when S ∪ N is too large.
  bool update(const std::vector<char>& constrained, const Eigen::MatrixXd& X, Eigen::MatrixXd* F) {
    if (!has_base) return false;
    const int nv = static_cast<int>(constrained.size());
    std::vector<int> S, R, N;
    std::vector<int> idx(nv, -1);
    for (int v = 0; v < nv; ++v) {
      if (constrained[v] && !base_constrained[v]) idx[v] = static_cast<int>(S.size()), S.push_back(v);
      if (base_constrained[v] && !constrained[v]) idx[v] = static_cast<int>(R.size()), R.push_back(v);
    }
    const int* outer = L.outerIndexPtr();
    const int* inner = L.innerIndexPtr();
    const double* val = L.valuePtr();
    auto free_both = [&](int j) { return !constrained[j] && !base_constrained[j]; };
    for (int r : R)
      for (int k = outer[r]; k < outer[r + 1]; ++k) {
        const int j = inner[k];
        if (j != r && free_both(j) && idx[j] < 0) idx[j] = static_cast<int>(N.size()), N.push_back(j);
      }
    const int nS = static_cast<int>(S.size()), nR = static_cast<int>(R.size()), nN = static_cast<int>(N.size());
    if (nS + nN > kMaxUpdateRows || nR > kMaxUpdateRows) return false;
    const std::vector<int>& iperm = system->inverse_ordering();
    Eigen::MatrixXd X0 = X;  // the new values on C0 ∩ C1; 0 on S (free in A0) and on R
    for (int v = 0; v < nv; ++v)
      if (!(constrained[v] && base_constrained[v])) X0.row(v).setZero();
    const Eigen::MatrixXd y = rhs(base_constrained, X0);
    Eigen::MatrixXd Xt(nv, 3);
    system->solve(y.data(), 3, Xt.data());
    if (nS + nR == 0) {
      *F = std::move(Xt);
      return true;
    }
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nS + nN, nS + nN);
    if (nS + nN > 0) {
      std::vector<std::vector<std::pair<int, double>>> cols;
      cols.reserve(nS + nN);
      for (int v : S) cols.push_back({{iperm[v], 1.0}});
      for (int v : N) cols.push_back({{iperm[v], 1.0}});
      numerics::PathSolve ps;
      if (!ps.run(supernodes, cols, kMaxUpdateValues, 1e300)) return false;
      std::vector<int> rows;
      Eigen::MatrixXd Z;
      ps.gather(supernodes, &rows, &Z);
      G.selfadjointView<Eigen::Upper>().rankUpdate(Z.transpose());
      G.triangularView<Eigen::StrictlyLower>() = G.transpose();
    }
    Eigen::MatrixXd BN = Eigen::MatrixXd::Zero(nN, nR), LR = Eigen::MatrixXd::Zero(nR, nR), WRc = Eigen::MatrixXd::Zero(nR, 3);
    for (int r : R)
      for (int k = outer[r]; k < outer[r + 1]; ++k) {
        const int j = inner[k];
        if (j == r) {
          LR(idx[r], idx[r]) += val[k];
          continue;
        }
        const double w = -val[k];
        if (base_constrained[j] && !constrained[j]) LR(idx[r], idx[j]) -= w;  // j ∈ R
        else if (constrained[j]) WRc.row(idx[r]) += w * X.row(j);
        else BN(idx[j], idx[r]) = w;  // j ∈ N
      }
    Eigen::MatrixXd xS(nS, 3), xN(nN, 3);
    for (int i = 0; i < nS; ++i) xS.row(i) = Xt.row(S[i]);
    for (int i = 0; i < nN; ++i) xN.row(i) = Xt.row(N[i]);
    const Eigen::MatrixXd GSB = G.block(0, nS, nS, nN) * BN;
    const Eigen::MatrixXd GBB = BN.transpose() * G.block(nS, nS, nN, nN) * BN;
    Eigen::MatrixXd M(nS + nR, nS + nR), b(nS + nR, 3);
    M.topLeftCorner(nS, nS) = G.topLeftCorner(nS, nS);
    M.topRightCorner(nS, nR) = GSB;
    M.bottomLeftCorner(nR, nS) = GSB.transpose();
    M.bottomRightCorner(nR, nR) = GBB - LR;
    for (int i = 0; i < nS; ++i) b.row(i) = X.row(S[i]) - xS.row(i);
    b.bottomRows(nR) = -(WRc + BN.transpose() * xN);
    const Eigen::MatrixXd sol = M.fullPivLu().solve(b);
    if (!sol.allFinite()) return false;
    Eigen::MatrixXd E = Eigen::MatrixXd::Zero(nv, 3), D(nv, 3);
    for (int i = 0; i < nS; ++i) E.row(S[i]) = sol.row(i);
    const Eigen::MatrixXd tauN = BN * sol.bottomRows(nR);
    for (int i = 0; i < nN; ++i) E.row(N[i]) += tauN.row(i);
    system->solve(E.data(), 3, D.data());
    *F = Xt + D;
    for (int i = 0; i < nR; ++i) F->row(R[i]) = sol.row(nS + i);
    for (int v = 0; v < nv; ++v)  // the constrained rows exactly
      if (constrained[v]) F->row(v) = X.row(v);
    // Accepted when every free row's Laplacian residual is tiny (relative to its diagonal).
    double worst = 0;
    for (int i = 0; i < nv; ++i) {
      if (constrained[i]) continue;
      Eigen::RowVector3d res = Eigen::RowVector3d::Zero();
      for (int k = outer[i]; k < outer[i + 1]; ++k) res += val[k] * F->row(inner[k]);
      double diag = 0;
      for (int k = outer[i]; k < outer[i + 1]; ++k)
        if (inner[k] == i) diag = val[k];
      const double scale = std::max(diag, 1e-300) * std::max(1.0, F->row(i).cwiseAbs().maxCoeff());
      worst = std::max(worst, res.cwiseAbs().maxCoeff() / scale);
      if (!std::isfinite(worst)) return false;
    }
    return worst <= kUpdateTolerance;
  }
};

FeatureLineFieldSolver::FeatureLineFieldSolver(const Mesh& mesh, const Topology& topo, const FieldOptions& o,
                                               std::vector<int> ordering)
    : impl_(std::make_unique<Impl>()) {
  detail::check_mesh_topology(mesh, topo, kWhere);
  if (!(o.min_norm >= 0) || !std::isfinite(o.min_norm))
    throw InputError(kWhere, "min_norm", "must be finite and >= 0");
  impl_->mesh = &mesh;
  impl_->topo = &topo;
  impl_->options = o;
  CotanOptions co;
  co.clamp_negative = o.clamp_negative_cotan;
  co.max_abs_cot = o.max_abs_cot;
  impl_->weights = cotan_weights(mesh, topo, co);
  numerics::drop_negligible(topo, impl_->weights, kNegligibleWeight);
  impl_->L = laplacian_from_weights(topo, impl_->weights);
  const int nv = mesh.num_vertices();
  if (!ordering.empty()) numerics::check_permutation(ordering, nv, kWhere, "ordering");
  Impl& s = *impl_;
  // The upper triangle: per column j the rows i <= j (L's columns are sorted).
  const int* outer = s.L.outerIndexPtr();
  const int* inner = s.L.innerIndexPtr();
  std::vector<int> col_start(nv + 1), col_rows;
  for (int j = 0; j < nv; ++j) {
    col_start[j] = static_cast<int>(s.source.size());
    for (int k = outer[j]; k < outer[j + 1]; ++k)
      if (inner[k] <= j) s.source.push_back(k), col_rows.push_back(inner[k]);
  }
  col_start[nv] = static_cast<int>(s.source.size());
  // The symbolic analysis and the factor's memory, once: a solve only fills in numbers.
  s.system = std::make_unique<numerics::SparseCholesky>(
      nv, col_start, col_rows, ordering.empty() ? numerics::Ordering::Auto : numerics::Ordering::Given, ordering,
      kWhere);
}

FeatureLineFieldSolver::~FeatureLineFieldSolver() = default;
FeatureLineFieldSolver::FeatureLineFieldSolver(FeatureLineFieldSolver&&) noexcept = default;
FeatureLineFieldSolver& FeatureLineFieldSolver::operator=(FeatureLineFieldSolver&&) noexcept = default;

FeatureLineField FeatureLineFieldSolver::solve(const std::vector<char>& valley, bool allow_update) {
  const Mesh& mesh = *impl_->mesh;
  const Topology& topo = *impl_->topo;
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles();
  if (static_cast<int>(valley.size()) != nt)
    throw InputError(kWhere, "valley_triangles",
                     "expected " + std::to_string(nt) + " flags, found " + std::to_string(valley.size()));
  FeatureLineField out;
  out.field.assign(nv, Vec3::Zero());
  out.boundary.assign(nv, 0);

  // Marked vertices: those of the valley triangles.
  std::vector<char> marked(nv, 0);
  for (int t = 0; t < nt; ++t)
    if (valley[t])
      for (int v : mesh.triangles[t]) marked[v] = 1;

  // Directions from the surrounding faces (exactly two marked vertices).
  std::vector<Vec3> dir(nv, Vec3::Zero());
  std::vector<char> on_surrounding(nv, 0);
  for (int t = 0; t < nt; ++t) {
    const Tri& tri = mesh.triangles[t];
    if (tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2]) continue;
    const int count = marked[tri[0]] + marked[tri[1]] + marked[tri[2]];
    if (count != 2) continue;
    int k = 0;
    while (marked[tri[k]]) ++k;
    const int q = tri[k], a = tri[(k + 1) % 3], m = tri[(k + 2) % 3];
    on_surrounding[a] = on_surrounding[m] = 1;
    const Vec3 am = mesh.positions[m] - mesh.positions[a], aq = mesh.positions[q] - mesh.positions[a];
    const double lam = am.norm();
    if (!(lam > 0)) continue;
    const Vec3 e = am / lam;
    const Vec3 d = aq - aq.dot(e) * e;
    const double ld = d.norm();
    if (!(ld > kCollinear * aq.norm()) || !std::isfinite(ld)) continue;  // q on the marked edge's line
    dir[a] += d / ld;
    dir[m] += d / ld;
  }

  // Fixed values: unit average directions. Marked vertices without one stay free (black).
  std::vector<char> fixed(nv, 0);
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(nv, 3);
  for (int v = 0; v < nv; ++v) {
    if (!marked[v]) continue;
    const double n = dir[v].norm();
    if (n > kMinDirection && std::isfinite(n)) {
      fixed[v] = 1;
      out.boundary[v] = 1;
      ++out.fixed_vertices;
      X.row(v) = (dir[v] / n).transpose();
    } else if (!on_surrounding[v]) {
      ++out.black_vertices;
    }
  }
  if (out.fixed_vertices == 0) return out;

  // Components over edges with non-zero weight; those without a fixed vertex are fixed at 0, so
  // that every free row is joined to a fixed one: with non-negative weights (the default clamp)
  // the matrix is then positive definite by construction.
  int num_components = 0;
  const std::vector<int> comp = connected_components(topo, impl_->weights, &num_components);
  std::vector<char> comp_has_fixed(num_components, 0);
  for (int v = 0; v < nv; ++v) comp_has_fixed[comp[v]] |= fixed[v];
  std::vector<char> constrained = fixed;  // fixed or dead (value 0)
  for (int v = 0; v < nv; ++v)
    if (!comp_has_fixed[comp[v]]) constrained[v] = 1;

  Impl& s = *impl_;
  Eigen::MatrixXd F;
  out.updated = allow_update && s.update(constrained, X, &F);
  if (!out.updated) F = s.global(constrained, X);
  if (!F.allFinite()) throw SolverError(std::string(kWhere) + ": the Laplace solve gave non-finite values");

  const double min_norm = impl_->options.min_norm;
  for (int v = 0; v < nv; ++v) {
    if (!comp_has_fixed[comp[v]]) continue;
    const Vec3 f = F.row(v).transpose();
    const double n = f.norm();
    out.field[v] = n >= min_norm && n > 0 ? Vec3(f / n) : Vec3::Zero();
  }
  return out;
}

FeatureLineField feature_line_field(const Mesh& mesh, const Topology& topo, const std::vector<char>& valley_triangles,
                                    const FieldOptions& options) {
  FeatureLineFieldSolver solver(mesh, topo, options);
  return solver.solve(valley_triangles);
}

}  // namespace polychrome
