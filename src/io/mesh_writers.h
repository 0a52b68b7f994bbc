// polychrome — the mesh writers behind write_mesh (internal). Each writes one format to a
// stream; colors is #V RGB in [0,1] or nullptr for none.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "polychrome/mesh.h"

namespace polychrome::io_detail {

void write_ply(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors);
void write_obj(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors);
void write_off(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors);
/// Binary glTF 2.0 (one buffer in the BIN chunk).
void write_glb(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors);
/// glTF 2.0 JSON with the buffer embedded as a base64 data URI.
void write_gltf(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors);

/// A color channel in [0,1] (NaN → 0) as 0..255.
inline unsigned char to_byte(double c) {
  if (!(c > 0.0)) return 0;
  if (c >= 1.0) return 255;
  return static_cast<unsigned char>(c * 255.0 + 0.5);
}

}  // namespace polychrome::io_detail
