// polychrome — scribbles drawn onto a mesh's vertex colors, to show them in a picture.
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/scribbles.h"

namespace polychrome {

struct OverlayOptions {
  double width = 0.006;                 ///< painted band half-width, as a fraction of the bounding-box diagonal
  Vec3 feature_line_color = Vec3(0, 0, 0);  ///< color of hand-drawn feature lines
};

/// Returns `base` (#V colors) with every stroke painted in its color and every feature line in
/// feature_line_color: the vertices of the triangles the polyline crosses (stroke_triangles) and
/// those reached from them over edges while within `width` × diagonal of the crossing vertex
/// they grew from. Later strokes paint over earlier ones. Throws InputError when base is not #V
/// colors or a point names a face or vertex the mesh does not have.
std::vector<Vec3> paint_scribbles(const Mesh& mesh, const Scribbles& scribbles, std::vector<Vec3> base,
                                  const OverlayOptions& options = {});

}  // namespace polychrome
