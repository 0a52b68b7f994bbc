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

#include "polychrome/descriptors/spin_descriptors.h"
#include "polychrome/field/feature_line_field.h"
#include "polychrome/field/valleys.h"
#include "polychrome/mesh.h"
#include "polychrome/progress.h"
#include "polychrome/propagation/concavity_weights.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/propagation/label_refinement.h"
#include "polychrome/propagation/weights.h"
#include "polychrome/scribbles.h"
#include "polychrome/topology.h"

namespace polychrome {

enum class Method {
  Basic,  ///< Section 3 only: similarity s_ij (Eq. 2) into the weights (Eq. 4)
  Full,   ///< Sections 3 + 4: penalized similarity ŝ_ij = s_ij (1 − P_ij) (Eq. 8)
};

// WeightMode (Literal, Global) is declared in propagation/weights.h.

struct ColorizerOptions {
  Method method = Method::Full;
  WeightMode weights = WeightMode::Global;
  // Further per-stage options live in the stage headers and are added here by the stages.
  SpinOptions spin;                 ///< the descriptor of Sec. 3.1
  /// Weights for `weights` (its mode field is ignored: `weights` decides). See weights.h.
  WeightOptions weight_options;
  /// Full: the global scale c comes from the unpenalized s instead of ŝ (notes §9: ŝ measured better).
  bool scale_from_unpenalized = false;
  /// Full: ŝ = s (1 − penalty_strength · P); 1 is Eq. 8.
  double penalty_strength = 1.0;
  /// Full: P ← P^penalty_power before Eq. 8 (1 is Eq. 7; < 1 strengthens small angles).
  double penalty_power = 1.0;
  /// Sec. 4.2 valley faces. threshold = 0.2 (rtsc's 0.1 is geometry's default): fewer weak valleys
  /// cutting regions apart. PSB dev set, with geometric_power 2: 0.15 → 0.9208, 0.2 → 0.9210,
  /// 0.25 → 0.9175, 0.3 → 0.9156.
  ValleyOptions valleys = [] {
    ValleyOptions v;
    v.threshold = 0.2;
    return v;
  }();
  /// Sec. 4.2 feature-line field. min_norm = 0.3 (measured; geometry's default 1e-8): where the
  /// harmonic field's vectors cancel (|F| before normalization < 0.3) its direction is noise and
  /// would put penalties, i.e. barriers, across regions far from any valley; there F = 0, P = 0.
  FieldOptions field = [] {
    FieldOptions f;
    f.min_norm = 0.3;
    return f;
  }();
  /// Lai et al.'s concave-crease factor multiplied into the geometric weight (concavity_weights.h);
  /// off (strength 0): PSB dev full 0.9210 → 0.9105 / 0.9144 / 0.9182 at strength 5 / 2 / 3 with
  /// convex η 0 (airplanes 0.725 → 0.890 at 5, but birds, hands, octopus and ants lose more).
  ConcavityOptions concavity;
  /// Face labels snapped to the best border inside the fuzzy band (label_refinement.h).
  RefinementOptions refinement;
  PropagationOptions solver;        ///< the linear system of Sec. 3.2
  /// Factorize the propagation system at the end of preprocessing (LabelPropagator::prefactor):
  /// the first solve is then an update (0.16 s instead of 0.55 s at 400K faces) for 0.43 s more
  /// preprocessing.
  bool prefactor = true;
  ProgressCallback progress;  ///< optional; called during preprocessing
};

/// The result of one propagation.
struct Coloring {
  std::vector<Vec3> vertex_colors;  ///< #V RGB in [0,1]; uncolored components keep the input color (or #808080)
  std::vector<int> vertex_labels;   ///< #V label 0..K-1, or -1 in components without a scribble
  std::vector<int> face_labels;     ///< #F input faces: the label with the largest mean over the face's vertices
  int uncolored_vertices = 0;       ///< vertices in components without any scribble
  double solve_seconds = 0;
};

/// Preprocessing timings per stage, in seconds.
struct PreprocessTimings {
  double curvature = 0, descriptors = 0, distances = 0, valleys = 0, field = 0, weights = 0, total = 0;
  double factor = 0;  ///< ColorizerOptions::prefactor's factorization
};

class Colorizer {
 public:
  Colorizer(const Mesh& mesh, const ColorizerOptions& options = {});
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

  /// Convenience: scribbles → constraints (and feature lines) → solve.
  Coloring colorize(const Scribbles& scribbles);

  /// The propagation probabilities of the last solve (#V × K, row-major; see LabelProbabilities).
  const LabelProbabilities& last_probabilities() const;

  /// The preprocessed state (everything but the mesh itself) in a binary stream, so that a
  /// cache keyed by the mesh content can skip preprocessing. Loading checks a magic number, the
  /// format version and the sizes against the mesh, and throws InputError on a mismatch.
  void save_preprocessed(std::ostream& out) const;
  static Colorizer load_preprocessed(const Mesh& mesh, std::istream& in, const ColorizerOptions& options = {});

  // What the algorithm sees (for `polychrome analyze` and the app's overlays).
  const std::vector<double>& mean_curvature() const;   ///< #V H(v)
  const std::vector<double>& similarity() const;       ///< #E s_ij (Eq. 2)
  const std::vector<double>& penalty() const;          ///< #E P_ij (Eq. 7); zeros for Basic
  const std::vector<char>& valley_triangles() const;   ///< #T 1 where a valley passes (incl. feature lines)
  const std::vector<Vec3>& field() const;              ///< #V unit feature-line field F(v) (0 where undefined)

 private:
  Colorizer();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace polychrome
