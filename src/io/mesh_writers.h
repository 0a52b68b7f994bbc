// polychrome — the mesh writers behind write_mesh (internal). Each writes one format to a
// stream; colors is #V RGB in [0,1] or nullptr for none.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include "polychrome/mesh.h"

namespace polychrome {
struct FaceRegions;
}

namespace polychrome::io_detail {

/// What the region-aware writers get besides the mesh (nullptr members: the plain writers).
struct WriteExtras {
  const FaceRegions* regions = nullptr;
  std::string mtl_name;     ///< OBJ: the `mtllib` file name ("" → none)
  double scale_to_mm = 0;   ///< 3MF
};

void write_ply(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras = {});
void write_obj(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras = {});
void write_off(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras = {});
/// Binary glTF 2.0 (one buffer in the BIN chunk).
void write_glb(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras = {});
/// glTF 2.0 JSON with the buffer embedded as a base64 data URI.
void write_gltf(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras = {});

/// OBJ's material library for the regions (newmtl region_k / Kd).
void write_mtl(std::ostream& os, const FaceRegions& regions);
/// 3MF package (a zip: [Content_Types].xml, _rels/.rels, 3D/3dmodel.model); needs extras.regions.
void write_3mf(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras = {});

/// A color channel in [0,1] (NaN → 0) as 0..255.
inline unsigned char to_byte(double c) {
  if (!(c > 0.0)) return 0;
  if (c >= 1.0) return 255;
  return static_cast<unsigned char>(c * 255.0 + 0.5);
}

}  // namespace polychrome::io_detail
