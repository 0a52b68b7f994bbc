// polychrome — the colorization session: everything the geometry fixes is computed once
// (Sections 3.1 and 4), then each scribble set is answered by the propagation of Sec. 3.2.
//
//   Colorizer c(mesh, options);               // preprocessing
//   Coloring out = c.solve(constraints);      // per scribble set; reuses what it can
//
// Thread-compatibility: one Colorizer is used by one thread at a time (the server locks).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <iosfwd>

#include "polychrome/mesh.h"
#include "polychrome/propagation/colorizer_options.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/scribbles/scribbles_format.h"
#include "polychrome/scribbles/surface_locator.h"
#include "polychrome/topology.h"

namespace polychrome {

/// The result of one propagation.
struct Coloring {
  std::vector<Vec3> vertex_colors;  ///< #V RGB in [0,1]; uncolored components keep the input color (or #808080)
  std::vector<int> vertex_labels;   ///< #V label 0..K-1, or -1 in components without a scribble
  std::vector<int> face_labels;     ///< #F input faces: the label with the largest mean over the face's vertices
  int uncolored_vertices = 0;       ///< vertices in components without any scribble
  double solve_seconds = 0;
  /// A first answer to a change too large for an update (LabelProbabilities::approximate): the
  /// strokes' vertices have their colors, the rest is close; rebase() computes the exact result
  /// and the next solve() of the same constraints returns it.
  bool approximate = false;
};

/// Preprocessing timings per stage, in seconds.
struct PreprocessTimings {
  double curvature = 0, descriptors = 0, distances = 0, valleys = 0, field = 0, weights = 0, total = 0;
  double factor = 0;  ///< ColorizerOptions::prefactor's factorization
};

class Colorizer {
 public:
  Colorizer(const Mesh& mesh, const ColorizerOptions& options = {});
  /// The same, taking the mesh over instead of copying it (a 6.4M-face mesh is ~280 MB).
  Colorizer(Mesh&& mesh, const ColorizerOptions& options = {});
  ~Colorizer();
  Colorizer(Colorizer&&) noexcept;
  Colorizer& operator=(Colorizer&&) noexcept;

  const Mesh& mesh() const;
  const Topology& topology() const;
  const SurfaceLocator& locator() const;
  const ColorizerOptions& options() const;
  const PreprocessTimings& timings() const;

  /// Switches between the Section 3 and the full method (both weight sets are kept).
  void set_method(Method m);
  /// Hand-drawn feature lines (Fig. 9): these triangles count as valley faces too; the
  /// field, penalties and weights are recomputed. Pass {} to remove them all.
  void set_feature_triangles(const std::vector<int>& triangles);

  /// Propagates the constraints (Sec. 3.2). Reuses the previous factorization and solution
  /// when only some strokes were added or removed since the last call.
  Coloring solve(const Constraints& constraints);

  /// For idle time after a solve (LabelPropagator::rebase): when the last solve was an update,
  /// refactorize at its strokes so that the next added or removed stroke is a small update.
  /// Returns the seconds it took (0: nothing to do).
  double rebase();
  /// The last solve was approximate and rebase() has not yet computed its exact result.
  bool exact_pending() const;

  /// Convenience: scribbles → constraints (and feature lines) → solve.
  Coloring colorize(const Scribbles& scribbles);

  /// Per constrained vertex of `constraints`, which must be those of the last solve: 1 where its
  /// stroke is a correction (correction_strokes.h: leave-one-out, each candidate's solve an update
  /// of the propagator's factorization, LabelPropagator::solve_update, which leaves the session as
  /// it was; a candidate no update can answer is no correction). refine_face_labels' `corrections`;
  /// solve() passes them itself.
  std::vector<char> correction_strokes(const Constraints& constraints, const CorrectionOptions& options = {});

  /// The propagation probabilities of the last solve (#V × K, row-major; see LabelProbabilities).
  const LabelProbabilities& last_probabilities() const;

  /// The preprocessed state (everything but the mesh itself) in a binary stream, so that a
  /// cache keyed by the mesh content can skip preprocessing. Loading checks a magic number, the
  /// format version and the sizes against the mesh, and throws InputError on a mismatch. The
  /// saved factorization is read from `in` straight into the new session's factor (no copy).
  void save_preprocessed(std::ostream& out) const;
  static Colorizer load_preprocessed(const Mesh& mesh, std::istream& in, const ColorizerOptions& options = {});
  /// The same, taking the mesh over (one copy in memory during the load); when it throws, `mesh`
  /// is given back as it was.
  static Colorizer load_preprocessed(Mesh&& mesh, std::istream& in, const ColorizerOptions& options = {});

  // What the algorithm sees (for `polychrome analyze` and the app's overlays).
  const std::vector<double>& mean_curvature() const;   ///< #V H(v)
  /// #E part cues multiplied into the cut's costs (RefinementOptions::minima, shape_diameter;
  /// empty when both are 0): refine_face_labels' last argument wherever face labels are cut.
  const std::vector<double>& cut_factors() const;
  /// #V shape diameter (shape_diameter.h) this session cast for its part cues, or took from a
  /// saved state; empty when none was cast (the cues off, or ShapeDiameterOptions::given).
  const std::vector<double>& shape_diameter() const;
  const std::vector<double>& similarity() const;       ///< #E s_ij (Eq. 2)
  const std::vector<double>& penalty() const;          ///< #E P_ij (Eq. 7); zeros for Basic
  const std::vector<char>& valley_triangles() const;   ///< #T 1 where a valley passes (incl. feature lines)
  const std::vector<Vec3>& field() const;              ///< #V unit feature-line field F(v) (0 where undefined)
  /// The propagation weights of method m (of topology()'s edges; empty for Full before it is computed).
  const PropagationWeights& weights(Method m) const;

 private:
  Colorizer();
  void load_state(std::istream& in, const ColorizerOptions& options);  // into a session holding its mesh
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Colors, labels and face labels of propagated probabilities (what Colorizer::solve returns:
/// colors mix the label colors by probability, labels are the leading probability, face labels
/// the leading mean over the face's vertices; face_labels = false leaves them empty).
Coloring coloring_from_probabilities(const Mesh& mesh, const Constraints& constraints, const LabelProbabilities& lp,
                                     bool face_labels = true);

}  // namespace polychrome
