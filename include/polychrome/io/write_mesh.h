// polychrome — mesh and label writers. Every writer is atomic: it writes a temporary file
// beside the target and renames it, so a failed run leaves no partial file behind.
#pragma once

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "polychrome/mesh.h"

namespace polychrome {

/// Writes the mesh with per-vertex colors (#V RGB in [0,1]; nullptr: the mesh's own colors,
/// or none) by extension: .ply (binary LE, float x y z — double if a coordinate is beyond
/// float range — and uchar red green blue), .obj (v x y z r g b, positions in the shortest
/// form that reads back exactly), .off (COFF, r g b a 0..255), .glb / .gltf (glTF 2.0:
/// POSITION with min/max, COLOR_0 as linear float RGB — glTF colors are linear, so the sRGB
/// colors are decoded —, uint32 indices of the triangulation). Input faces are written as
/// given (polygons stay polygons except in glTF). Without colors, the plain formats are
/// written (no color properties). Throws InputError for a color count other than #V, face
/// ids out of range, or a mesh glTF cannot hold; OutputError when the file system fails.
void write_mesh(const std::string& path, const Mesh& mesh, const std::vector<Vec3>* vertex_colors = nullptr);

/// The same into a string (for the server's downloads); format is "ply", "obj", "off", "glb"
/// or "gltf".
std::string write_mesh_to_string(const std::string& format, const Mesh& mesh, const std::vector<Vec3>* vertex_colors);

/// One integer per line (the PSB .seg format).
void write_labels(const std::string& path, const std::vector<int>& labels);

/// Calls body with a stream on a temporary file beside `path`, then renames it into place.
/// On any exception the temporary is removed and the exception rethrown (as OutputError
/// when the file system failed).
void atomic_write(const std::string& path, const std::function<void(std::ostream&)>& body);

}  // namespace polychrome
