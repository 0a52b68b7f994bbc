// Sec. 4.2. The linear system keeps the pattern of the whole cotangent Laplacian for every valley
// set: a fixed vertex's row and column become those of the identity (its value moves to the
// right-hand side), so CHOLMOD's symbolic analysis is done once per mesh and each new valley set
// (hand-drawn feature lines) costs one numeric factorization. CHOLMOD is called directly (as in
// propagation/label_propagation.cpp) with the same relaxed supernodes and, when given, the
// propagation system's fill-reducing order (same pattern): Eigen's CholmodSupernodalLLT, used
// before, factorized this matrix 1.9x slower (0.82 s against 0.43 s at 200K vertices), mostly
// for touching fresh memory during the factorization (core/cholmod_memory.h).
#include "polychrome/field/feature_line_field.h"

#include <cholmod.h>

#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include "../core/cholmod_memory.h"
#include "../geometry/checks.h"
#include "polychrome/error.h"
#include "polychrome/geometry/cotan_laplacian.h"

namespace polychrome {

struct FeatureLineFieldSolver::Impl {
  const Mesh* mesh;
  const Topology* topo;
  FieldOptions options;
  std::vector<double> weights;             // #E cotangent weights (clamped if asked)
  Eigen::SparseMatrix<double> L;           // full Laplacian, its pattern reused for every system
  std::vector<int> ordering;               // #V fill-reducing order, or empty (CHOLMOD chooses)
  cholmod_common cc{};
  bool started = false;
  cholmod_sparse* A = nullptr;             // the upper triangle of L's pattern (stype 1)
  std::vector<int> source;                 // per entry of A: its index in L's storage
  cholmod_factor* factor = nullptr;        // analyzed and allocated in the constructor

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    if (!started) return;
    if (factor) cholmod_free_factor(&factor, &cc);
    if (A) cholmod_free_sparse(&A, &cc);
    cholmod_finish(&cc);
  }
  void check(const char* what) const {
    if (cc.status < CHOLMOD_OK || cc.status == CHOLMOD_NOT_POSDEF)
      throw SolverError(std::string("field/feature_line_field: CHOLMOD failed in ") + what + " (status " +
                        std::to_string(cc.status) + ")");
  }
};

FeatureLineFieldSolver::FeatureLineFieldSolver(const Mesh& mesh, const Topology& topo, const FieldOptions& o,
                                               std::vector<int> ordering)
    : impl_(std::make_unique<Impl>()) {
  detail::check_mesh_topology(mesh, topo, "field/feature_line_field");
  if (!(o.min_norm >= 0) || !std::isfinite(o.min_norm))
    throw InputError("field/feature_line_field", "min_norm", "must be finite and >= 0");
  impl_->mesh = &mesh;
  impl_->topo = &topo;
  impl_->options = o;
  CotanOptions co;
  co.clamp_negative = o.clamp_negative_cotan;
  co.max_abs_cot = o.max_abs_cot;
  impl_->weights = cotan_weights(mesh, topo, co);
  impl_->L = laplacian_from_weights(topo, impl_->weights);
  const int nv = mesh.num_vertices();
  if (!ordering.empty()) {
    std::vector<char> seen(nv, 0);
    bool ok = static_cast<int>(ordering.size()) == nv;
    for (size_t k = 0; ok && k < ordering.size(); ++k) {
      const int v = ordering[k];
      ok = v >= 0 && v < nv && !seen[v];
      if (ok) seen[v] = 1;
    }
    if (!ok) throw InputError("field/feature_line_field", "ordering", "is not a permutation of the mesh's vertices");
    impl_->ordering = std::move(ordering);
  }
  Impl& s = *impl_;
  cholmod_start(&s.cc);
  s.started = true;
  s.cc.supernodal = CHOLMOD_SUPERNODAL;
  s.cc.final_ll = true;
  // Relaxed supernode amalgamation (defaults 4/16/48, 0.8/0.1/0.05), as in the propagation system.
  s.cc.nrelax[0] = 16, s.cc.nrelax[1] = 48, s.cc.nrelax[2] = 128;
  s.cc.zrelax[0] = 0.9, s.cc.zrelax[1] = 0.3, s.cc.zrelax[2] = 0.1;
  if (!s.ordering.empty()) {
    s.cc.nmethods = 1;
    s.cc.method[0].ordering = CHOLMOD_GIVEN;
  }
  // The upper triangle: per column j the rows i <= j (L's columns are sorted).
  const int* outer = s.L.outerIndexPtr();
  const int* inner = s.L.innerIndexPtr();
  for (int j = 0; j < nv; ++j)
    for (int k = outer[j]; k < outer[j + 1]; ++k)
      if (inner[k] <= j) s.source.push_back(k);
  s.A = cholmod_allocate_sparse(nv, nv, s.source.size(), /*sorted*/ 1, /*packed*/ 1, /*stype*/ 1, CHOLMOD_REAL, &s.cc);
  s.check("allocating the matrix");
  int* Ap = static_cast<int*>(s.A->p);
  int* Ai = static_cast<int*>(s.A->i);
  size_t q = 0;
  for (int j = 0; j < nv; ++j) {
    Ap[j] = static_cast<int>(q);
    for (int k = outer[j]; k < outer[j + 1]; ++k)
      if (inner[k] <= j) Ai[q++] = inner[k];
  }
  Ap[nv] = static_cast<int>(q);
  // The symbolic analysis and the factor's memory, once: a solve only fills in numbers.
  s.factor = s.ordering.empty() ? cholmod_analyze(s.A, &s.cc)
                                : cholmod_analyze_p(s.A, s.ordering.data(), nullptr, 0, &s.cc);
  s.check("the symbolic analysis");
  detail::allocate_supernodal_factor(s.factor, s.cc);  // warm memory for every factorization
  s.check("allocating the factor");
}

FeatureLineFieldSolver::~FeatureLineFieldSolver() = default;
FeatureLineFieldSolver::FeatureLineFieldSolver(FeatureLineFieldSolver&&) noexcept = default;
FeatureLineFieldSolver& FeatureLineFieldSolver::operator=(FeatureLineFieldSolver&&) noexcept = default;

FeatureLineField FeatureLineFieldSolver::solve(const std::vector<char>& valley) {
  const Mesh& mesh = *impl_->mesh;
  const Topology& topo = *impl_->topo;
  const int nv = mesh.num_vertices(), nt = mesh.num_triangles();
  if (static_cast<int>(valley.size()) != nt)
    throw InputError("field/feature_line_field", "valley_triangles",
                     "expected " + std::to_string(nt) + " flags, found " + std::to_string(valley.size()));
  FeatureLineField out;
  out.field.assign(nv, Vec3::Zero());
  out.boundary.assign(nv, 0);

  // Marked vertices: those of the valley triangles.
  std::vector<char> marked(nv, 0);
  for (int t = 0; t < nt; ++t)
    if (valley[t])
      for (int v : mesh.triangles[t]) marked[v] = 1;

  // Directions from the surrounding faces (exactly two marked vertices; notes §8).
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
    if (!(ld > 1e-12 * aq.norm()) || !std::isfinite(ld)) continue;  // q on the marked edge's line
    dir[a] += d / ld;
    dir[m] += d / ld;
  }

  // Fixed values: unit average directions. Marked vertices without one stay free (black).
  std::vector<char> fixed(nv, 0);
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(nv, 3);
  for (int v = 0; v < nv; ++v) {
    if (!marked[v]) continue;
    const double n = dir[v].norm();
    if (n > 1e-12 && std::isfinite(n)) {
      fixed[v] = 1;
      out.boundary[v] = 1;
      ++out.fixed_vertices;
      X.row(v) = (dir[v] / n).transpose();
    } else if (!on_surrounding[v]) {
      ++out.black_vertices;
    }
  }
  if (out.fixed_vertices == 0) return out;

  // Components over edges with non-zero weight; those without a fixed vertex are fixed at 0.
  std::vector<int> comp(nv, -1), stack;
  std::vector<char> comp_has_fixed;
  for (int s = 0; s < nv; ++s) {
    if (comp[s] >= 0) continue;
    const int c = static_cast<int>(comp_has_fixed.size());
    comp_has_fixed.push_back(0);
    comp[s] = c;
    stack.push_back(s);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      comp_has_fixed[c] |= fixed[v];
      for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
        const int u = topo.ring_vertex[i];
        if (comp[u] < 0 && impl_->weights[topo.ring_edge[i]] != 0.0) comp[u] = c, stack.push_back(u);
      }
    }
  }
  std::vector<char> constrained = fixed;  // fixed or dead (value 0)
  for (int v = 0; v < nv; ++v)
    if (!comp_has_fixed[comp[v]]) constrained[v] = 1;

  // A = L with constrained rows/columns replaced by the identity; B = −L_fc X_c, or X_c.
  Eigen::SparseMatrix<double> A = impl_->L;
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(nv, 3);
  {
    const int* outer = A.outerIndexPtr();
    const int* inner = A.innerIndexPtr();
    double* val = A.valuePtr();
    for (int j = 0; j < nv; ++j) {
      for (int k = outer[j]; k < outer[j + 1]; ++k) {
        const int i = inner[k];
        if (i == j) {
          if (constrained[j]) val[k] = 1.0;
          continue;
        }
        if (constrained[j] && !constrained[i]) B.row(i) -= val[k] * X.row(j);
        if (constrained[i] || constrained[j]) val[k] = 0.0;  // explicit zeros keep the pattern
      }
    }
    for (int v = 0; v < nv; ++v)
      if (constrained[v]) B.row(v) = X.row(v);
  }
  Impl& s = *impl_;
  double* Ax = static_cast<double*>(s.A->x);
  const double* val = A.valuePtr();
  for (size_t p = 0; p < s.source.size(); ++p) Ax[p] = val[s.source[p]];
  cholmod_factorize(s.A, s.factor, &s.cc);
  s.check("the factorization of the Laplace system");
  cholmod_dense* Bd = cholmod_allocate_dense(nv, 3, nv, CHOLMOD_REAL, &s.cc);
  s.check("allocating the right-hand sides");
  Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(Bd->x), nv, 3) = B;
  cholmod_dense* Xd = cholmod_solve(CHOLMOD_A, s.factor, Bd, &s.cc);
  cholmod_free_dense(&Bd, &s.cc);
  if (!Xd) throw SolverError("field/feature_line_field: the Laplace solve failed (CHOLMOD)");
  const Eigen::MatrixXd F = Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(Xd->x), nv, 3);
  cholmod_free_dense(&Xd, &s.cc);
  if (!F.allFinite()) throw SolverError("field/feature_line_field: the Laplace solve gave non-finite values");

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
