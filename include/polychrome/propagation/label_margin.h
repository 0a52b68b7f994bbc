// polychrome — "scribble here next": how sure the propagation is at each vertex (the margin
// between its two leading labels' propagated values) and the largest uncertain regions.
#pragma once

#include <array>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/propagation/label_propagation.h"
#include "polychrome/topology.h"

namespace polychrome {

struct MarginOptions {
  /// A vertex is uncertain where its margin is below this (probabilities sum to 1, so the
  /// margin is in [0, 1]; 0.2 = the leading label has less than 0.6 against the second's 0.4).
  double threshold = 0.2;
  /// Regions are returned largest first, at most this many.
  int max_regions = 8;
  /// Regions smaller than this share of the colored surface area are dropped.
  double min_area_fraction = 0.001;
  /// true: a region is one border band, the connected uncertain vertices whose two leading labels
  /// are the same pair. false (the default): every connected set of uncertain vertices is one
  /// region, so the bands of borders that meet (at a junction, or where a part is narrow) merge.
  /// The robot user's hint needed more strokes with the bands (README, "Strokes a user needs").
  bool per_label_pair = false;
};

/// One connected region of uncertain vertices.
struct UncertainRegion {
  double area = 0;        ///< Σ vertex (Voronoi) areas of its vertices
  /// The region's vertex farthest (along edges) from its border: the middle of a band, where a
  /// stroke settles the most (nearest the area-weighted centroid when the region has no border).
  int center_vertex = -1;
  Vec3 center = Vec3::Zero();  ///< that vertex's position (on the surface, inside the region)
  double radius = 0;      ///< largest distance from `center` to a vertex of the region
  double min_margin = 1;  ///< the smallest margin inside it
  /// The two leading labels at `center_vertex` (the leading one first): with per_label_pair, the
  /// two labels every vertex of the region lies between.
  std::array<int, 2> labels{-1, -1};
  std::vector<int> vertices;  ///< its vertices, sorted
};

struct LabelMargin {
  /// #V: P_first − P_second of the vertex's propagated values; 1 where only one label exists,
  /// NaN where no scribble reaches (uncolored components).
  std::vector<double> margin;
  /// Connected (over mesh edges) regions of vertices with margin < threshold, largest area first.
  std::vector<UncertainRegion> regions;
};

/// Per-vertex margins of a propagation result (#V; NaN for uncolored vertices).
std::vector<double> label_margins(const LabelProbabilities& lp);

/// The margins and the largest uncertain regions of `lp` on `mesh`.
LabelMargin label_margin(const Mesh& mesh, const Topology& topo, const LabelProbabilities& lp,
                         const MarginOptions& options = {});

}  // namespace polychrome
