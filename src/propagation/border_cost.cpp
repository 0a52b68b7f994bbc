// polychrome — a face labeling's border cost in the cut's crease metric (border_cost.h).
#include "polychrome/propagation/border_cost.h"

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "polychrome/error.h"

namespace polychrome {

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
  // The cut's dual costs (label_refinement.cpp): the mean of d over every edge.
  const std::vector<double> d = concavity_distances(mesh, topo, crease);
  double mean_d = 0;
  for (double x : d) mean_d += x;
  mean_d = d.empty() ? 0 : mean_d / static_cast<double>(d.size());
  double cost = 0;
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    if (topo.edge_triangle_offset[e + 1] - topo.edge_triangle_offset[e] != 2) continue;
    const int f = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e]]];
    const int g = mesh.triangle_face[topo.edge_triangles[topo.edge_triangle_offset[e] + 1]];
    if (f == g || face_labels[f] == face_labels[g]) continue;
    const double len = (mesh.positions[topo.edges[e][0]] - mesh.positions[topo.edges[e][1]]).norm();
    cost += len * (mean_d > 0 ? std::exp(-crease.strength * d[e] / mean_d) : 1.0);
  }
  return cost / std::sqrt(area);
}

}  // namespace polychrome
