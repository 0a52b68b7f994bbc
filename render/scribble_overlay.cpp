#include "scribble_overlay.h"

#include <deque>

#include "polychrome/error.h"
#include "polychrome/topology.h"

namespace polychrome {

namespace {

/// Paints the band around one polyline: a breadth-first growth from the crossed triangles'
/// vertices, each reached vertex remembering the seed it grew from (an approximate geodesic
/// band, enough for a picture).
void paint_polyline(const Mesh& mesh, const Topology& topo, const SurfaceLocator& locator,
                    const std::vector<ScribblePoint>& points, const Vec3& color, double radius,
                    std::vector<Vec3>* colors, std::vector<int>* stamp, int id) {
  std::deque<std::pair<int, int>> queue;  // (vertex, its seed vertex)
  for (int t : stroke_triangles(mesh, topo, locator, points))
    for (int v : mesh.triangles[t])
      if ((*stamp)[v] != id) (*stamp)[v] = id, queue.emplace_back(v, v);
  while (!queue.empty()) {
    auto [v, seed] = queue.front();
    queue.pop_front();
    (*colors)[v] = color;
    for (int i = topo.ring_offset[v]; i < topo.ring_offset[v + 1]; ++i) {
      const int u = topo.ring_vertex[i];
      if ((*stamp)[u] == id || (mesh.positions[u] - mesh.positions[seed]).norm() > radius) continue;
      (*stamp)[u] = id;
      queue.emplace_back(u, seed);
    }
  }
}

}  // namespace

std::vector<Vec3> paint_scribbles(const Mesh& mesh, const Scribbles& scribbles, std::vector<Vec3> base,
                                  const OverlayOptions& options) {
  if (static_cast<int>(base.size()) != mesh.num_vertices())
    throw InputError("scribble overlay", "colors",
                     std::to_string(base.size()) + " colors for " + std::to_string(mesh.num_vertices()) + " vertices");
  validate_scribbles(scribbles, mesh);
  if (scribbles.strokes.empty() && scribbles.feature_lines.empty()) return base;
  const Topology topo = build_topology(mesh);
  const SurfaceLocator locator(mesh);
  const double radius = options.width * bounding_box_diagonal(mesh);
  std::vector<int> stamp(mesh.num_vertices(), -1);
  int id = 0;
  for (const Stroke& s : scribbles.strokes)
    paint_polyline(mesh, topo, locator, s.points, s.rgb, radius, &base, &stamp, id++);
  for (const FeatureLine& f : scribbles.feature_lines)
    paint_polyline(mesh, topo, locator, f.points, options.feature_line_color, radius, &base, &stamp, id++);
  return base;
}

}  // namespace polychrome
