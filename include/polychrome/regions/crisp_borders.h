// polychrome — crisp region borders: the mesh cut along the curves where the two leading
// labels' propagated probabilities are equal, so that every output triangle lies in one region
// (the paper's "remeshing at color transitions", Sec. 7 future work).
//
// Inside a triangle each P_k is linear (barycentric interpolation of the vertices' values), so
// the region of label k, {x : P_k(x) ≥ P_j(x) ∀j}, is a convex polygon and each border
// P_a = P_b is a straight segment. The stage:
//   1. per mesh edge (computed once, keyed by the edge, so neighbours share the cut points and
//      no crack opens): the upper envelope of the K linear functions along the edge gives its
//      label runs; runs shorter than snap_fraction of the edge are dropped (a cut point that
//      close to a vertex moves onto the vertex; two cut points that close merge), so no cut
//      point lies within snap_fraction · |edge| of a vertex or of another cut point;
//   2. per triangle: one label on its whole boundary → kept whole. Two runs, each containing a
//      corner → one straight cut between the two cut points (exact: P_a − P_b is linear).
//      Otherwise (three or more regions meet, or a region only touches one edge) → one new
//      vertex inside, where the pairwise borders meet: the point P_a = P_b = P_c for three
//      labels (exact), else the mean of the cut points, blended towards the centroid so that
//      each of its barycentric coordinates is ≥ min(1/6, 5·snap_fraction/3); every boundary run
//      becomes a fan around it. A label holding one whole side and nothing else (its cut points
//      snapped onto the corners) gives that side to its neighbours: the side becomes the border.
// Guarantees: input vertices keep their order and positions, new vertices come after them;
// every output triangle has area ≥ 1% of the input triangle it came from (with the default
// snap_fraction 0.1: ≥ snap² of it for a straight cut, ≥ snap/6 for a fan around the inside
// vertex; smaller snap fractions trade this bound for exactness); a closed manifold input gives a closed manifold output (every cut point is shared
// by both triangles of its edge, inside vertices are surrounded by a disk of triangles); the
// total area is unchanged.
#pragma once

#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/propagation/label_propagation.h"

namespace polychrome {

struct CrispOptions {
  /// Label runs shorter than this fraction of their edge are dropped (snapping cut points to
  /// vertices or merging them). 0.1 bounds every output triangle's area below by 1% of its
  /// source triangle. Must lie in [0, 0.25).
  double snap_fraction = 0.1;
};

struct CrispMesh {
  /// Positions: the input's #V vertices first, in order, then the new cut / junction vertices.
  /// One face per triangle (polygons of the input are triangulated).
  Mesh mesh;
  std::vector<int> triangle_labels;    ///< #T' the region (label 0..K-1, -1 uncolored) of each output triangle
  std::vector<int> source_triangle;    ///< #T' the input triangle each output triangle lies in
  std::vector<double> vertex_probabilities;  ///< #V' × K interpolated P (row-major)
  int num_input_vertices = 0;
  int num_labels = 0;
  int cut_triangles = 0;               ///< input triangles that were cut
};

/// Cuts `mesh` along the borders of the propagation `p` (#V × K from Colorizer::last_probabilities).
/// Output triangles are ordered by label (uncolored, -1, last), then by source triangle, so each
/// region is one contiguous range. Throws InputError when p does not match the mesh.
CrispMesh crisp_borders(const Mesh& mesh, const LabelProbabilities& p, const CrispOptions& options = {});

/// Per output vertex colors: the interpolated Σ_k P_k color_k (uncolored vertices: `fallback`,
/// #V of the input, e.g. the colors of the Coloring for the input vertices).
std::vector<Vec3> crisp_vertex_colors(const CrispMesh& crisp, const std::vector<Vec3>& label_rgb,
                                      const std::vector<Vec3>& input_vertex_colors);

/// Total length of the borders between different labels: the edges whose two faces have
/// different triangle labels (crisp or whole-face labels alike). labels: one per mesh triangle.
double region_border_length(const Mesh& mesh, const std::vector<int>& triangle_labels);

}  // namespace polychrome
