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

/// Regions for the writers: every face lies in one region (e.g. the output of crisp_borders).
struct FaceRegions {
  std::vector<int> face_labels;    ///< #F: label 0..K-1 of each input face, -1 for none
  std::vector<Vec3> label_colors;  ///< K region colors, sRGB in [0,1]
  Vec3 unlabeled_color{0.5, 0.5, 0.5};  ///< the color of faces with label -1
};

struct RegionWriteOptions {
  /// 3MF only: scale uniformly so that the longest side of the bounding box is this many
  /// millimetres (0: coordinates are written as millimetres unchanged).
  double scale_to_mm = 0;
};

/// Like write_mesh, and every face carries its region: .ply adds face `red green blue`
/// properties (vertex colors stay); .obj writes `mtllib NAME.mtl` and one `usemtl region_k`
/// wherever the region changes (one per region when faces are grouped by region, as crisp
/// output is), with NAME.mtl (`Kd` = the region color) written beside it (both files
/// atomically; a failure leaves neither); .glb / .gltf write one primitive and one material
/// (baseColorFactor = the region color, linear) per region, without COLOR_0 (it would multiply
/// the material color); .off as write_mesh; .3mf (see write_3mf.h) the multi-material package.
/// Throws InputError when face_labels is not #F long or a label has no color.
void write_mesh_regions(const std::string& path, const Mesh& mesh, const std::vector<Vec3>* vertex_colors,
                        const FaceRegions& regions, const RegionWriteOptions& options = {});

/// The same into a string; format "ply", "obj" (usemtl lines, no mtllib: there is no file to
/// name), "off", "glb", "gltf" or "3mf".
std::string write_mesh_regions_to_string(const std::string& format, const Mesh& mesh,
                                         const std::vector<Vec3>* vertex_colors, const FaceRegions& regions,
                                         const RegionWriteOptions& options = {});

/// One integer per line (the PSB .seg format).
void write_labels(const std::string& path, const std::vector<int>& labels);

/// Calls body with a stream on a temporary file beside `path`, then renames it into place.
/// On any exception the temporary is removed and the exception rethrown (as OutputError
/// when the file system failed).
void atomic_write(const std::string& path, const std::function<void(std::ostream&)>& body);

}  // namespace polychrome
