#include "polychrome/descriptors/edge_similarity.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polychrome/error.h"

namespace polychrome {

std::vector<double> edge_diffusion_distances(const Topology& topo, const std::vector<DiffusionPyramid>& pyramids) {
  const size_t ne = topo.edges.size();
  for (size_t e = 0; e < ne; ++e)
    for (int v : topo.edges[e])
      if (v < 0 || static_cast<size_t>(v) >= pyramids.size())
        throw InputError("descriptors/edge_similarity", "edge " + std::to_string(e),
                         "vertex " + std::to_string(v) + " has no descriptor (" + std::to_string(pyramids.size()) +
                             " given)");
  std::vector<double> D(ne);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ne, 8192), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t e = r.begin(); e != r.end(); ++e) D[e] = pyramid_distance(pyramids[topo.edges[e][0]], pyramids[topo.edges[e][1]]);
  });
  return D;
}

std::vector<double> edge_similarity(const std::vector<double>& distances) {
  double max_d = 0;
  for (size_t e = 0; e < distances.size(); ++e) {
    if (!(std::isfinite(distances[e]) && distances[e] >= 0))
      throw InputError("descriptors/edge_similarity", "edge " + std::to_string(e),
                       "distance must be finite and >= 0, got " + std::to_string(distances[e]));
    max_d = std::max(max_d, distances[e]);
  }
  std::vector<double> s(distances.size(), 1.0);
  if (max_d > 0)
    for (size_t e = 0; e < s.size(); ++e) s[e] = (max_d - distances[e]) / max_d;
  return s;
}

}  // namespace polychrome
