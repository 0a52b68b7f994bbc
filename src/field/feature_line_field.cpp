// Sec. 4.2. The linear system keeps the pattern of the whole cotangent Laplacian for every valley
// set: a fixed vertex's row and column become those of the identity (its value moves to the
// right-hand side), so CHOLMOD's symbolic analysis is done once per mesh and each new valley set
// (hand-drawn feature lines) costs one numeric factorization.
#include "polychrome/field/feature_line_field.h"

#include <cmath>

#include <Eigen/CholmodSupport>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>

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
  std::vector<int> diag;                   // #V position of (v, v) in L's storage
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> cholmod;
  bool analyzed = false;
};

FeatureLineFieldSolver::FeatureLineFieldSolver(const Mesh& mesh, const Topology& topo, const FieldOptions& o)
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
  impl_->diag.assign(nv, -1);
  for (int v = 0; v < nv; ++v)
    for (int k = impl_->L.outerIndexPtr()[v]; k < impl_->L.outerIndexPtr()[v + 1]; ++k)
      if (impl_->L.innerIndexPtr()[k] == v) impl_->diag[v] = k;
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
  if (!impl_->analyzed) {
    impl_->cholmod.analyzePattern(A);
    impl_->analyzed = true;
  }
  impl_->cholmod.factorize(A);
  if (impl_->cholmod.info() != Eigen::Success)
    throw SolverError("field/feature_line_field: the Laplace system could not be factorized (CHOLMOD)");
  Eigen::MatrixXd F = impl_->cholmod.solve(B);
  if (impl_->cholmod.info() != Eigen::Success || !F.allFinite())
    throw SolverError("field/feature_line_field: the Laplace solve failed or gave non-finite values");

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
