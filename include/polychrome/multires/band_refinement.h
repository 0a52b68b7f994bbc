// polychrome — the multiresolution path, step 3: the full-resolution solve in a band around the
// region borders, so that borders transferred from the proxy become as sharp as a full solve.
//
// The band: vertices whose two leading transferred probabilities are within `margin` of each
// other or that share a triangle with a vertex of another leading label, dilated by `rings`
// one-rings. The geometry the weights need (curvature, descriptors, valleys, field, penalties:
// the whole preprocessing of colorizer.h) is computed on a sub-mesh of the band grown by
// `context_rings` more rings, at input resolution. The band is then solved with the
// sub-mesh's propagation weights (Eq. 3): Σ_j w_ij (x_i − x_j) = 0 for every band vertex not
// under a stroke, with the transferred values held fixed (Dirichlet) outside the band and the
// strokes' indicators on their vertices.
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/propagation/colorizer_options.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/scribbles/scribble_constraints.h"

namespace polychrome {

struct BandOptions {
  double margin = 0.2;  ///< seeds: p(first) − p(second) below this
  /// One-rings the seeds grow by; −1: 2 + ⌈1.5 √(#T / #T proxy)⌉, the proxy's edge length in
  /// input edges with room on both sides.
  int rings = -1;
  /// More rings of geometry around the band: the spin images reach 8 bin widths (= median edges).
  int context_rings = 8;
};

struct BandStats {
  int band_vertices = 0;     ///< re-solved
  int context_vertices = 0;  ///< in the sub-mesh (band included)
  int context_triangles = 0;
  int rings = 0;             ///< the rings used
  double preprocess_seconds = 0, solve_seconds = 0;
};

/// Re-solves `transferred` (#V × K, from transfer_probabilities) in the band; `constraints` are
/// the strokes on the input mesh (scribble_constraints). proxy_triangles sets the automatic
/// ring count (0: rings must be given). Returns the refined probabilities (outside the band:
/// unchanged).
LabelProbabilities refine_band(const Mesh& mesh, const LabelProbabilities& transferred, const Constraints& constraints,
                               const ColorizerOptions& options, const BandOptions& band, int proxy_triangles,
                               BandStats* stats = nullptr);

/// The vertices of the band (flags, #V) that refine_band() re-solves.
std::vector<char> border_band(const Mesh& mesh, const LabelProbabilities& transferred, double margin, int rings);

}  // namespace polychrome
