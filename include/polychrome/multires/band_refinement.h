// polychrome — the multiresolution path, step 3: the full-resolution solve in a band around the
// region borders, so that borders transferred from the proxy become as sharp as a full solve.
//
// The band: vertices whose two leading transferred probabilities are within `margin` of each
// other or that share a triangle with a vertex of another leading label, dilated by `rings`
// one-rings. The weights are those of the full pipeline at input resolution, computed on a
// sub-mesh of the band grown by `context_rings` more rings: curvature, spin descriptors,
// diffusion distances and similarities s (Eq. 2), the geometric factor, all local. The
// feature-line field of the full method is not local (a global solve from valleys detected
// after a smoothing of about 0.5% of the diagonal): computed on the sub-mesh alone it differs
// from the full mesh's and measured worse (README, "The proxy path"), so the field comes from
// the proxy, interpolated at the band's vertices (`field_at`), and gives the penalties P
// (Eq. 6-7) on the band's own edges, ŝ = s (1 − P) (Eq. 8). The band is then solved with these
// weights (Eq. 3): Σ_j w_ij (x_i − x_j) = 0 for every band vertex not under a stroke, with the
// transferred values held fixed (Dirichlet) outside the band and the strokes' indicators on
// their vertices.
#pragma once

#include <functional>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/propagation/colorizer_options.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/scribbles/scribble_constraints.h"

namespace polychrome {

struct BandOptions {
  /// Seeds: p(first) − p(second) below this, besides the vertices of triangles whose corners lead
  /// with different labels (0: those alone; the band then follows the borders only).
  double margin = 0.0;
  /// One-rings the seeds grow by; −1: 2 + ⌈1.5 √(#T / #T proxy)⌉, the proxy's edge length in
  /// input edges with room on both sides.
  int rings = -1;
  /// More rings of geometry around the band: the spin images reach 8 bin widths (= median edges).
  int context_rings = 8;
  /// The band is solved in chunks of at most this many vertices (slabs along the longest axis),
  /// each with its own sub-mesh pipeline: this bounds the band's memory (a few KB per vertex).
  int max_chunk_vertices = 200000;
};

struct BandStats {
  int band_vertices = 0;     ///< re-solved
  int context_vertices = 0;  ///< in the sub-meshes (band included; summed over the chunks)
  int context_triangles = 0;
  int rings = 0;             ///< the rings used
  double preprocess_seconds = 0, solve_seconds = 0;
};

/// The feature-line field at an input vertex (any length; normalized here, 0 = undefined).
using FieldAt = std::function<Vec3(int vertex)>;

/// Re-solves `transferred` (#V × K, from transfer_probabilities) in the band; `constraints` are
/// the strokes on the input mesh (scribble_constraints). proxy_triangles sets the automatic
/// ring count (0: rings must be given). For the full method, field_at gives the field (without
/// it the sub-mesh runs the whole preprocessing, its own valleys and field included). Returns
/// the refined probabilities (outside the band: unchanged).
LabelProbabilities refine_band(const Mesh& mesh, const LabelProbabilities& transferred, const Constraints& constraints,
                               const ColorizerOptions& options, const BandOptions& band, int proxy_triangles,
                               const FieldAt& field_at = {}, BandStats* stats = nullptr);

/// The vertices of the band (flags, #V) that refine_band() re-solves.
std::vector<char> border_band(const Mesh& mesh, const LabelProbabilities& transferred, double margin, int rings);

}  // namespace polychrome
