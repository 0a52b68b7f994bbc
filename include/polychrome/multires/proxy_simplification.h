// polychrome — the multiresolution path, step 1: a simplified proxy of the input mesh on which
// the whole pipeline runs when the full resolution would not fit (or by option).
//
// meshoptimizer's meshopt_simplify (quadric-error edge collapses, Garland & Heckbert 1997)
// keeps a subset of the input vertices at their input positions: every proxy vertex is an
// input vertex, which makes the transfer back exact there (probability_transfer.h).
#pragma once

#include <vector>

#include "polychrome/mesh.h"

namespace polychrome {

struct ProxyOptions {
  int target_faces = 400000;  ///< triangles wanted in the proxy (meshopt may stop above it)
  /// Largest deformation accepted, relative to the mesh extent (meshopt's target_error); large
  /// so that the face count, not the error, stops the simplification.
  double max_relative_error = 1.0;
  /// A mesh component that the simplification collapsed away entirely (meshopt removes the
  /// degenerate triangles of a closed component collapsed to a point) or left with fewer than
  /// this many triangles keeps its input triangles instead.
  int min_component_triangles = 4;
};

/// A proxy of a mesh: its vertices are a subset of the input's.
struct Proxy {
  Mesh mesh;                  ///< one input face per triangle; colors carried when the input has them
  std::vector<int> full_of;   ///< #Vp: the input vertex each proxy vertex is
  std::vector<int> proxy_of;  ///< #V: the proxy vertex of each input vertex, or −1 when not kept
  int restored_components = 0;  ///< components kept at input resolution (min_component_triangles)
  double relative_error = 0;    ///< meshopt's resulting error, relative to the mesh extent
  double seconds = 0;
};

/// Simplifies mesh.triangles towards options.target_faces. A mesh already at or below the target
/// gives a copy of its triangulation. Throws InputError on a target below 1.
Proxy simplify_to_proxy(const Mesh& mesh, const ProxyOptions& options = {});

}  // namespace polychrome
