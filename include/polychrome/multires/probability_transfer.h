// polychrome — the multiresolution path, step 2: from the proxy back to the input mesh, and strokes from the input to the proxy.
//
// Each input vertex takes the values at its closest point on the proxy surface, interpolated
// barycentrically on the proxy triangle there (exact: an AABB tree, SurfaceLocator). A vertex
// the proxy kept takes its own proxy vertex's values unchanged. A linear function of position
// on a flat part is transferred exactly. The user's strokes go the other way: each constrained
// input vertex becomes the nearest corner of its closest proxy triangle.
#pragma once

#include <array>
#include <vector>

#include "polychrome/multires/proxy_simplification.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/scribbles/scribble_constraints.h"
#include "polychrome/scribbles/surface_locator.h"

namespace polychrome {

/// Where each input vertex reads the proxy: Σ_k weights[v][k] · value(corners[v][k]).
struct TransferMap {
  std::vector<std::array<int, 3>> corners;     ///< #V proxy vertex ids ({p, p, p} for a kept vertex)
  std::vector<std::array<double, 3>> weights;  ///< #V barycentric weights (sum 1)
  /// Vertices whose closest proxy point lay on another mesh component (thin gaps): they take the
  /// map of a neighbour in their own component instead.
  int reassigned = 0;
  double seconds = 0;
};

/// The map of every input vertex. proxy_locator is a SurfaceLocator of proxy.mesh (the proxy's
/// Colorizer has one). threads ≥ 1 run the closest-point queries.
TransferMap proxy_transfer_map(const Mesh& mesh, const Proxy& proxy, const SurfaceLocator& proxy_locator, int threads = 2);

/// #Vp × K row-major values → #V × K.
std::vector<double> transfer_rows(const TransferMap& map, const std::vector<double>& proxy_rows, int K);

/// The proxy's probabilities at input resolution; a vertex is colored when any corner it reads is
/// (and reads only colored corners: rows of uncolored proxy vertices are 0, not a probability).
LabelProbabilities transfer_probabilities(const TransferMap& map, const LabelProbabilities& proxy);
/// The same into `out`, reusing its storage (the per-stroke path).
void transfer_probabilities(const TransferMap& map, const LabelProbabilities& proxy, LabelProbabilities& out);

/// The input mesh's constraints on the proxy: a kept vertex stays itself, any other becomes the
/// corner of the closest proxy triangle nearest to it. Where several land
/// on one proxy vertex, the kept vertex's own label wins, else the highest input vertex id's.
/// Labels and colors are kept.
Constraints proxy_constraints(const Mesh& mesh, const Proxy& proxy, const SurfaceLocator& proxy_locator,
                              const Constraints& full);

}  // namespace polychrome
