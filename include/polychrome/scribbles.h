// polychrome — the scribble file (version 1) and how strokes become constraints.
//
//   { "format": "polychrome-scribbles", "version": 1,
//     "strokes": [ { "color": "#rrggbb", "points": [ P, ... ] }, ... ],
//     "feature_lines": [ { "points": [ P, ... ] }, ... ] }
//
// P is {"face": F, "bary": [a, b, c]} (a point in input face F; for a polygon, the
// barycentric coordinates refer to its first three vertices), {"vertex": V}, or
// {"position": [x, y, z]} (snapped to the closest surface point).
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "polychrome/mesh.h"
#include "polychrome/topology.h"

namespace polychrome {

struct ScribblePoint {
  enum class Kind { Face, Vertex, Position };
  Kind kind = Kind::Vertex;
  int face = -1;                       ///< Kind::Face: input face id
  std::array<double, 3> bary{};        ///< Kind::Face: barycentric coordinates (sum 1, >= 0)
  int vertex = -1;                     ///< Kind::Vertex: vertex id
  Vec3 position = Vec3::Zero();        ///< Kind::Position: a point near the surface
};

struct Stroke {
  std::string color;                   ///< "#rrggbb" as written (lower-cased)
  Vec3 rgb = Vec3::Zero();             ///< the color in [0,1]
  std::vector<ScribblePoint> points;
};

struct FeatureLine {
  std::vector<ScribblePoint> points;
};

struct Scribbles {
  std::vector<Stroke> strokes;
  std::vector<FeatureLine> feature_lines;
};

/// Parses and validates the format (JSON syntax, "format", "version" <= 1, colors, finite
/// numbers, bary >= 0 summing to 1 within 1e-6). Throws InputError("<source>: <place>: <problem>").
/// An empty stroke list is allowed here; `colorize` refuses it.
Scribbles parse_scribbles(const std::string& json_text, const std::string& source = "<scribbles>");
/// Reads and parses a file; InputError("<path>: cannot read: <reason>") when it cannot be read.
Scribbles read_scribbles(const std::string& path);
/// The stroke's color as lower-case "#rrggbb": `color` when it is one, else `rgb` rounded.
std::string stroke_color(const Stroke& s);
/// Serializes to the version-1 format (round-trips through parse_scribbles).
std::string scribbles_to_json(const Scribbles& s);
/// Checks face and vertex ids against the mesh; throws InputError naming the stroke and point.
void validate_scribbles(const Scribbles& s, const Mesh& mesh, const std::string& source = "<scribbles>");

/// The user-defined constraints of the paper's Section 3.
struct Constraints {
  std::vector<int> vertices;           ///< constrained vertex ids, sorted, unique
  std::vector<int> labels;             ///< label of each constrained vertex (0..K-1)
  std::vector<std::string> label_colors;  ///< K "#rrggbb": distinct stroke colors, first appearance order
  std::vector<Vec3> label_rgb;         ///< K colors in [0,1]
  int num_labels() const { return static_cast<int>(label_colors.size()); }
};

/// Locates scribble points on the mesh (closest surface point queries for positions).
/// Exact (an AABB tree over the triangles, not a nearest-vertex approximation); keeps its own
/// copy of the geometry; const queries are safe from several threads at once.
class SurfaceLocator {
 public:
  explicit SurfaceLocator(const Mesh& mesh);
  ~SurfaceLocator();
  SurfaceLocator(const SurfaceLocator&) = delete;
  SurfaceLocator& operator=(const SurfaceLocator&) = delete;
  /// Closest point on the surface: returns the triangle and writes barycentric coords.
  /// Returns -1 (bary = 0) for an empty mesh or a non-finite p. `bary` may be null.
  int closest_triangle(const Vec3& p, Vec3* bary) const;

  /// The exact closest surface point (Ericson's point-triangle routine on the tree's candidates).
  struct Hit {
    int triangle = -1;               ///< -1 when the mesh has no triangle or p is not finite
    Vec3 bary = Vec3::Zero();        ///< barycentric coordinates in that triangle
    Vec3 point = Vec3::Zero();       ///< the closest surface point
    double distance = std::numeric_limits<double>::infinity();  ///< |p − point|
  };
  Hit closest(const Vec3& p) const;

  /// Triangles of input face f (Mesh::triangle_face inverted), in triangle order; 0 / -1
  /// for an id out of range.
  int num_face_triangles(int face) const;
  int face_triangle(int face, int k) const;

 private:
  struct Impl;
  Impl* impl_;
};

/// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection, Sec. 5.1.5);
/// writes its barycentric coordinates. Zero-area triangles are handled (closest edge point).
Vec3 closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* bary);

/// The triangles a polyline of scribble points passes through, in order, including the
/// triangles crossed between consecutive points (a walk along the surface between them).
std::vector<int> stroke_triangles(const Mesh& mesh, const Topology& topo, const SurfaceLocator& locator,
                                  const std::vector<ScribblePoint>& points);

/// Paper Sec. 3: "for each face the scribble passes through, the closest vertex is colorized
/// with the color of the scribble." Labels are the distinct stroke colors in order of first
/// appearance. A vertex hit by several strokes takes the last one.
Constraints scribble_constraints(const Mesh& mesh, const Topology& topo, const SurfaceLocator& locator,
                                 const Scribbles& s);

/// Triangles crossed by the hand-drawn feature lines (Fig. 9), sorted and unique.
std::vector<int> feature_line_triangles(const Mesh& mesh, const Topology& topo, const SurfaceLocator& locator,
                                        const Scribbles& s);

}  // namespace polychrome
