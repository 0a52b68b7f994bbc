// polychrome — pictures without a display: a colored mesh drawn offscreen with OSMesa
// (legacy fixed-function GL on Mesa's llvmpipe), written as PNG.
//
//   int w, h;
//   std::vector<uint8_t> rgba = render_rgba(mesh, &colors, RenderOptions{}, &w, &h);
//   write_png("out.png", rgba, w, h);
//
// Camera: +y is up, "front" looks at the mesh from +z (down −z), "right" from +x, "top" from +y
// (the front then at the bottom of the picture). Azimuth turns the camera about +y from +z toward
// +x; elevation lifts it above the xz plane. The projection is orthographic and fitted to the
// mesh's extent in the view, so the mesh fills the picture up to `margin` whatever the view.
//
// Shading: smooth area-weighted vertex normals, two directional lights fixed to the camera (a key
// light from the upper left, a weaker fill from the right) plus ambient, Lambert only (no
// specular, so colors stay what they are), lit on both sides so open meshes read from behind.
// Vertex colors are the diffuse and ambient material: the picture is color × shading.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "polychrome/mesh.h"

namespace polychrome {

/// The named views of `polychrome render --view`.
enum class View { Front, Back, Left, Right, Top, Bottom, Iso };

/// Parses "front", "back", "left", "right", "top", "bottom" or "iso"; throws InputError otherwise.
View parse_view(const std::string& name);
/// The camera angles of a named view in degrees: front (0, 0), right (90, 0), back (180, 0),
/// left (−90, 0), top (0, 90), bottom (0, −90), iso (45, 30).
void view_angles(View view, double* azimuth_deg, double* elevation_deg);

/// Parses "#rrggbb" (or "rrggbb") into RGB in [0,1]; throws InputError otherwise.
Vec3 parse_hex_color(const std::string& text);

struct RenderOptions {
  int width = 1024;                    ///< picture width in pixels (1 .. 16384)
  int height = 1024;                   ///< picture height in pixels (1 .. 16384)
  View view = View::Front;             ///< named view, unless both angles below are given
  std::optional<double> azimuth_deg;   ///< camera azimuth about +y, 0 = front, 90 = right
  std::optional<double> elevation_deg; ///< camera elevation above the xz plane, 90 = top
  Vec3 background = Vec3(1, 1, 1);     ///< background RGB in [0,1]
  Vec3 default_color = Vec3(200, 200, 200) / 255.0;  ///< mesh color when there are no colors (#c8c8c8)
  double margin = 0.04;                ///< empty border on each side, as a fraction of the picture
  int supersample = 2;                 ///< draws k× larger and box-filters down (antialiasing); 1 = off
  double ambient = 0.14;               ///< ambient light
  double key_light = 0.72;             ///< key light intensity (from the upper left, in front)
  double fill_light = 0.30;            ///< fill light intensity (from the right, in front)
};

/// Draws the mesh's triangles: colors is #V RGB in [0,1], or nullptr for the mesh's own colors,
/// or default_color when it has none. Returns w×h RGBA bytes, top row first (alpha 255), and
/// sets *w, *h. Throws InputError on bad options or a color count that is not #V, OutputError
/// when no offscreen context can be made. Thread-safe (calls are serialized).
std::vector<uint8_t> render_rgba(const Mesh& mesh, const std::vector<Vec3>* colors, const RenderOptions& options,
                                 int* w, int* h);

/// Writes w×h RGBA bytes (top row first) as an 8-bit PNG — RGB when every alpha is 255 — through
/// a temporary file beside `path` renamed into place. Throws OutputError (nothing left behind)
/// when the file cannot be written, InputError when rgba is not w×h×4 bytes.
void write_png(const std::string& path, const std::vector<uint8_t>& rgba, int w, int h);

/// Reads a PNG (any bit depth or color type) as RGBA bytes, top row first. Throws InputError.
std::vector<uint8_t> read_png(const std::string& path, int* w, int* h);

}  // namespace polychrome
