// polychrome — a face labeling's border cost in the cut's crease metric (border_cost.h).
#include "polychrome/propagation/border_cost.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "polychrome/error.h"

namespace polychrome {

std::vector<double> crease_cut_costs(const Mesh& mesh, const Topology& topo, const ConcavityOptions& crease) {
  const std::vector<double> d = concavity_distances(mesh, topo, crease);
  double mean_d = 0;
  for (double x : d) mean_d += x;
  mean_d = d.empty() ? 0 : mean_d / static_cast<double>(d.size());
  const size_t ne = topo.edges.size();
  std::vector<double> cost(ne, 0.0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ne, 16384), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t e = r.begin(); e < r.end(); ++e) {
      if (topo.edge_triangle_offset[e + 1] - topo.edge_triangle_offset[e] != 2) continue;
      const int f = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e]]];
      const int g = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e] + 1]];
      if (f == g) continue;
      const double len = (mesh.positions[topo.edges[e][0]] - mesh.positions[topo.edges[e][1]]).norm();
      cost[e] = len * (mean_d > 0 ? std::exp(-crease.strength * d[e] / mean_d) : 1.0);
    }
  });
  return cost;
}

double border_crease_cost(const Mesh& mesh, const Topology& topo, const std::vector<int>& face_labels,
                          const ConcavityOptions& crease) {
  constexpr const char* kWhere = "propagation/border_cost";
  if (static_cast<int>(face_labels.size()) != mesh.num_faces())
    throw InputError(kWhere, "face labels",
                     std::to_string(face_labels.size()) + " for " + std::to_string(mesh.num_faces()) + " faces");
  if (!(crease.strength >= 0 && std::isfinite(crease.strength)))
    throw InputError(kWhere, "crease.strength", "must be >= 0 and finite");
  double area = 0;
  for (const Tri& t : mesh.triangles)
    area += 0.5 * (mesh.positions[t[1]] - mesh.positions[t[0]]).cross(mesh.positions[t[2]] - mesh.positions[t[0]]).norm();
  if (!(area > 0)) return 0.0;
  const std::vector<double> edge_cost = crease_cut_costs(mesh, topo, crease);
  double cost = 0;
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    if (edge_cost[e] == 0) continue;  // no border there (or free to cut: adds nothing either way)
    const int f = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e]]];
    const int g = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e] + 1]];
    if (face_labels[f] != face_labels[g]) cost += edge_cost[e];
  }
  return cost / std::sqrt(area);
}

}  // namespace polychrome
