// polychrome server — the region exports: crisp meshes, 3MF, and the crisp geometry for the
// app's crisp view (routes registered by HttpServer; see web/README.md for the API).
#pragma once

#include <string>

#include "session.h"

namespace httplib {
class Server;
}

namespace polychrome::server {

/// The current coloring as `format` ("ply" | "glb" | "gltf" | "obj" | "off" | "3mf") with face
/// regions: crisp = the mesh cut along the region borders (crisp_borders), else the input faces
/// with their face labels. scale_to_mm: 3MF only (0: as is).
std::string export_regions(const Session& s, const std::string& format, bool crisp, double scale_to_mm = 0);

/// The crisp mesh for the app, little-endian: header u32 × 6 = {0x4D4F4547 'GEOM', 2, V', T', K, 0},
/// then f32 positions[3V'] (the input's V vertices first), u32 triangles[3T'], u32
/// triangle_face[T'] (the input face each triangle lies in), i32 triangle_label[T'] (-1:
/// uncolored), u8 label_rgb[3K] padded with zeros to a multiple of 4 bytes.
std::string crisp_geometry_binary(const Session& s, long* version = nullptr);

/// GET /api/crisp-geometry (register before any catch-all /api route).
void add_export_routes(httplib::Server& http, Session& s);

}  // namespace polychrome::server
