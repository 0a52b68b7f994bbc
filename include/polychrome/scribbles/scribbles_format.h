// polychrome — the scribble file (version 1): its types, parsing, validation and writing.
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
#include <string>
#include <vector>

#include "polychrome/mesh.h"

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

}  // namespace polychrome
