// polychrome — the options of a colorization session, one struct per stage, each default kept
// in its stage's struct (the measurements behind them: README, "Quality, measured").
#pragma once

#include <cstdint>
#include <limits>

#include "polychrome/descriptors/shape_diameter.h"
#include "polychrome/descriptors/spin_descriptors.h"
#include "polychrome/field/feature_line_field.h"
#include "polychrome/field/valleys.h"
#include "polychrome/progress.h"
#include "polychrome/propagation/border_cost.h"
#include "polychrome/propagation/bottleneck_labels.h"
#include "polychrome/propagation/concavity_weights.h"
#include "polychrome/propagation/distance_compensation.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/propagation/label_refinement.h"
#include "polychrome/propagation/minima_rule.h"
#include "polychrome/propagation/prior_propagation.h"
#include "polychrome/propagation/valley_gates.h"
#include "polychrome/propagation/weights.h"

namespace polychrome {

enum class Method {
  Basic,  ///< Section 3 only: similarity s_ij (Eq. 2) into the weights (Eq. 4)
  Full,   ///< Sections 3 + 4: penalized similarity ŝ_ij = s_ij (1 − P_ij) (Eq. 8)
};

struct ColorizerOptions {
  Method method = Method::Full;
  SpinOptions spin;                 ///< the descriptor of Sec. 3.1
  WeightOptions weights;            ///< similarities → weights (mode: Eq. 4 literal or global)
  /// Full: the global scale c comes from the unpenalized s instead of ŝ (ŝ measured better).
  bool scale_from_unpenalized = false;
  /// Full: ŝ = s (1 − penalty_strength · P); 1 is Eq. 8.
  double penalty_strength = 1.0;
  /// Full: P ← P^penalty_power before Eq. 8 (1 is Eq. 7; < 1 strengthens small angles).
  double penalty_power = 1.0;
  ValleyOptions valleys;            ///< Sec. 4.2 valley faces
  FieldOptions field;               ///< Sec. 4.2 feature-line field
  /// Lai et al.'s concave-crease factor multiplied into the geometric weight (concavity_weights.h);
  /// off by default (strength 0; measurements: README, "Quality, measured").
  ConcavityOptions concavity;
  /// Shape-diameter differences (Shapira et al. 2008) multiplied into the geometric weight
  /// (shape_diameter.h); on by default at strength 0.25 (README, "Quality, measured"). The proxy
  /// path casts it once at input resolution for the proxy and the band (multires/proxy_colorizer).
  ShapeDiameterOptions shape_diameter;
  /// The minima rule (Hoffman & Richards): lower weights at negative minima of the smaller
  /// principal curvature (minima_rule.h); on by default (strength 1; measurements: README, "Quality, measured").
  MinimaOptions minima;
  /// Labels of the uncertain vertices read by a maximum spanning forest of the propagation's
  /// weights instead of the argmax (bottleneck_labels.h); off by default (band 0; measurements:
  /// README, "Quality, measured"). Before the cut, which then starts from these labels.
  BottleneckOptions bottleneck;
  /// The propagated values multiplied by a growing function of each label's geodesic distance
  /// from its strokes, before labels and colors are read (distance_compensation.h); off (0).
  DistanceCompensationOptions distance_compensation;
  /// The same propagated values also read with other distance compensation strengths; the reading
  /// whose face labels' borders cost least in the cut's crease metric is kept (border_cost.h);
  /// off (empty).
  BorderChoiceOptions border_choice;
  /// The random walker with prior models (Grady 2005; prior_propagation.h): each vertex also
  /// pulled towards the labels whose strokes' features (shape diameter, curvature) it shares;
  /// off (strength 0). A new factorization per solve (the strokes shape the matrix).
  PriorOptions prior;
  /// Face labels snapped to the best border inside the fuzzy band (label_refinement.h).
  RefinementOptions refinement;
  /// Full: valleys keep their penalties only where a first solve without penalties puts a
  /// border near them (valley_gates.h).
  ValleyGateOptions valley_gates;
  PropagationOptions solver;        ///< the linear system of Sec. 3.2
  /// Factorize the propagation system at the end of preprocessing (LabelPropagator::prefactor):
  /// the first solve is then an update instead of a factorization.
  bool prefactor = true;
  /// Above this many vertices the state is lean: the normals and the curvature are freed once
  /// used (and not cached; the part cues recompute them), and the field's solver (a factor as large
  /// as the propagation system's, ~2.5 GiB at 3.2M vertices) is dropped once the field is computed
  /// and rebuilt, with the propagation system's order, when feature lines change, so that the two
  /// factors are never resident together (README, "Speed, measured"). The results do not depend on
  /// it (tests lower it to run the lean path on small meshes).
  int lean_above_vertices = 1000000;
  /// From this many vertices on, a propagation system analyzed from scratch whose solver.ordering
  /// is Metis is ordered by geometric nested dissection of the vertices' positions instead
  /// (numerics/geometric_dissection; FillOrdering::Suggested), and the field takes that order. Off
  /// by default (INT_MAX): ~4× cheaper than METIS, but its factor is 1.4–1.5× larger and its
  /// factorization ~3× costlier on Nefertiti (README, "Speed, measured"). 0: at every size.
  int geometric_ordering_vertices = std::numeric_limits<int>::max();
  ProgressCallback progress;        ///< optional; called during preprocessing
};

/// The hash of every option that shapes the preprocessed state (Colorizer::save_preprocessed):
/// spin, valleys and field. Both the preprocessing cache's key (preprocess_key) and the saved
/// state's own check derive from it. Not in it, because a loaded state applies them again:
/// method (a state serves both), weights, scale_from_unpenalized, penalty_strength,
/// penalty_power, concavity, shape_diameter, minima, bottleneck, distance_compensation, border_choice, prior, refinement (its part cues too), valley_gates, solver, prefactor,
/// lean_above_vertices, geometric_ordering_vertices, progress.
uint64_t preprocess_options_hash(const ColorizerOptions& options);

/// The hash of the shape diameter options that shape its per-vertex values (rays, cone_angle_deg,
/// max_samples, smoothing_passes; not strength, threshold, given_mean, which only turn the values
/// into factors, nor given). A saved state holds the values it cast and this hash: a loaded state
/// takes them when the hash of its options matches, else it casts the rays again.
uint64_t shape_diameter_cast_hash(const ShapeDiameterOptions& options);

/// Rejects option values outside their meaning: InputError("propagation/colorizer: options.<field>: <problem>").
void check_options(const ColorizerOptions& options);

}  // namespace polychrome
