// polychrome — stroke rasterization: the triangles a polyline of scribble points crosses on
// the surface, walking between consecutive points (the walk is described in the .cpp).
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/scribbles/scribbles_format.h"
#include "polychrome/scribbles/surface_locator.h"
#include "polychrome/topology.h"

namespace polychrome {

/// One triangle a stroke passes through and the stroke's piece inside it: the segment [a, b]
/// (a == b for a snapped sample; a triangle that bridges a gap gets the segment it bridges).
struct StrokeStep {
  int tri;
  Vec3 a, b;
};

/// The walk of a polyline of scribble points over the surface, one step per sample, in order
/// (consecutive steps may share a triangle). Points that cannot be located are skipped.
std::vector<StrokeStep> stroke_walk(const Mesh& mesh, const Topology& topo, const SurfaceLocator& locator,
                                    const std::vector<ScribblePoint>& points);

/// The triangles a polyline of scribble points passes through, in order, including the
/// triangles crossed between consecutive points (a walk along the surface between them).
std::vector<int> stroke_triangles(const Mesh& mesh, const Topology& topo, const SurfaceLocator& locator,
                                  const std::vector<ScribblePoint>& points);

}  // namespace polychrome
