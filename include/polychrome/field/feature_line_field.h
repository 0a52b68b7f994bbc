// polychrome — the feature line field of Sec. 4.1-4.2: unit vectors near the valleys pointing
// away from them, extended to the whole mesh as a harmonic field (Δf = 0, Eq. 5, per coordinate).
#pragma once

#include <memory>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct FieldOptions {
  /// w_ij ← max(w_ij, 0) in Eq. 5: keeps the maximum principle and the system positive definite
  /// (false, negative weights can make it indefinite: a SolverError).
  bool clamp_negative_cotan = true;
  double max_abs_cot = 1e5;          ///< |cot| clamp for near-degenerate angles
  /// |F| below this after the solve (before normalizing) gives F = 0: no direction, no penalty.
  /// 0.3, measured on the PSB dev set (README, "Quality, measured"): where the harmonic field's
  /// vectors cancel, far from any valley, their direction is noise and would put penalties, i.e.
  /// barriers, across regions. 1e-8 keeps every direction the solve defines.
  double min_norm = 0.3;
};

struct FeatureLineField {
  std::vector<Vec3> field;     ///< #V unit F(v), or 0 where undefined (no fixed vertex in its component, |F| tiny)
  std::vector<char> boundary;  ///< #V 1 for the vertices with a prescribed direction (Dirichlet values)
  int fixed_vertices = 0;      ///< count of boundary
  int black_vertices = 0;      ///< marked vertices on no surrounding face (left free, Fig. 5's black)
  bool updated = false;        ///< FeatureLineFieldSolver::solve: from the last factorization (no refactorization)
};

/// Sec. 4.2. The vertices of the valley triangles are marked; a surrounding face has exactly two
/// marked vertices a, m and one unmarked q. Its direction d = (q − a) − ((q − a)·ê)ê, ê = (m − a)/|m − a|
/// (perpendicular to the marked edge in the face's plane, toward q; docs/algorithm.md) is given to a and m,
/// normalized; a marked vertex gets the normalized average of its faces' directions. Those are the
/// Dirichlet values of Δf = 0 (Eq. 5, cotangent weights) solved for x, y, z with one sparse Cholesky
/// factorization (CHOLMOD); other vertices, the black ones included, are free. The result is
/// normalized per vertex. Vertices in components (of the graph of edges with non-zero weight;
/// weights below 1e-8 × the largest at either endpoint count as 0) without a fixed vertex get F = 0, so every free
/// row is joined to a fixed one and the system is positive definite by construction.
/// valley_triangles: #T flags. Throws InputError on a size mismatch, SolverError (an internal
/// error) if the factorization fails.
FeatureLineField feature_line_field(const Mesh& mesh, const Topology& topo, const std::vector<char>& valley_triangles,
                                    const FieldOptions& options = {});

/// The same computation for many valley sets on one mesh (hand-drawn feature lines, Fig. 9): the
/// cotangent weights and CHOLMOD's symbolic analysis are computed once (the system keeps the
/// pattern of the full Laplacian: fixed rows become identity rows), so each solve() costs one
/// numeric factorization and three triangular solves (numerics/sparse_cholesky). Keeps references to mesh and topo: they
/// must outlive the solver.
///
/// ordering: an optional fill-reducing order of the vertices (#V, a permutation; e.g.
/// LabelPropagator::ordering(), whose system has the same pattern): it replaces CHOLMOD's own
/// ordering step (AMD and METIS), the most expensive part of the field at a million faces.
/// Throws InputError when it is not a permutation of 0..#V−1.
class FeatureLineFieldSolver {
 public:
  FeatureLineFieldSolver(const Mesh& mesh, const Topology& topo, const FieldOptions& options = {},
                         std::vector<int> ordering = {});
  ~FeatureLineFieldSolver();
  FeatureLineFieldSolver(FeatureLineFieldSolver&&) noexcept;
  FeatureLineFieldSolver& operator=(FeatureLineFieldSolver&&) noexcept;

  /// allow_update: the field comes from the last global solve's factorization by a capacitance
  /// system over the vertices whose fixed state changed (a hand-drawn feature line added to or
  /// removed from the detected valleys; changed directions on fixed vertices cost nothing): two
  /// triangular solves of 3 columns and forward solves restricted to elimination-tree paths, no
  /// refactorization, equal to the global solve up to rounding (checked by the residual). Else
  /// (too many changed vertices, a failed check) — and always with allow_update = false — a
  /// numeric factorization, which becomes the base of later updates.
  FeatureLineField solve(const std::vector<char>& valley_triangles, bool allow_update = false);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace polychrome
