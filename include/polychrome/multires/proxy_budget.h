// polychrome — when the multiresolution path is taken, and at what proxy size.
#pragma once

#include <cstddef>

#include "polychrome/mesh.h"

namespace polychrome {

struct ProxyBudgetOptions {
  /// The largest proxy chosen automatically (preprocessing time grows with it: README, "Speed").
  int max_faces = 1600000;
  /// Input-resolution memory of the proxy path per triangle: the mesh, its topology and surface
  /// locator (stroke location), the transfer map and a few #V × K probability arrays (measured at
  /// 25.6M faces: 235 bytes per triangle at the stroke location's peak).
  double bytes_per_triangle = 300.0;
  /// ... and the band's sub-mesh pipeline, bounded by BandOptions::max_chunk_vertices.
  double band_bytes = 2.0 * (1ull << 30);
  /// The app (`serve --proxy auto`): above this many triangles the full preprocessing takes more
  /// than ~8 s on a 2-core machine (9 µs per triangle measured idle at 400K-1.6M), so the app
  /// works through a proxy ...
  int interactive_above = 1000000;
  /// ... of this many triangles (preprocessed in ~4 s; smaller when memory asks for it).
  int interactive_faces = 400000;
};

/// 0 when the full-resolution pipeline fits in `available` bytes (estimated_pipeline_bytes);
/// else the triangle count of the largest proxy (≤ max_faces) whose pipeline fits beside the
/// input-resolution part. At least 1000 (below that a proxy is no use: the caller tries anyway).
int auto_proxy_faces(const Mesh& mesh, size_t available, int labels = 8, const ProxyBudgetOptions& options = {});

/// The app's choice (`serve --proxy auto`): 0 (full resolution) for meshes of at most
/// interactive_above triangles that fit in memory; else min(interactive_faces, auto_proxy_faces)
/// — auto_proxy_faces when the full resolution does not fit.
int interactive_proxy_faces(const Mesh& mesh, size_t available, int labels = 8, const ProxyBudgetOptions& options = {});

}  // namespace polychrome
