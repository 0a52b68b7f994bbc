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
};

/// 0 when the full-resolution pipeline fits in `available` bytes (estimated_pipeline_bytes);
/// else the triangle count of the largest proxy (≤ max_faces) whose pipeline fits beside the
/// input-resolution part. At least 1000 (below that a proxy is no use: the caller tries anyway).
int auto_proxy_faces(const Mesh& mesh, size_t available, int labels = 8, const ProxyBudgetOptions& options = {});

}  // namespace polychrome
