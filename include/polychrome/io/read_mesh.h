// polychrome — mesh readers: OBJ, PLY (ASCII / binary LE / BE, face lists or tristrips),
// OFF / COFF, STL (ASCII / binary, vertices welded). Vertex and face order are kept.
//
// What each reader takes (details in src/io/read_<format>.cpp):
//   OBJ  `v x y z [r g b]`, `f` with i, i/t, i//n, i/t/n and negative (relative) indices;
//        other statements (vt vn g o s usemtl mtllib l ...) are ignored.
//   PLY  vertex x y z [+ red green blue | r g b], any property types; `face` list
//        vertex_indices / vertex_index; `tristrips` (-1 restarts a strip, odd triangles swap
//        their first two corners, degenerate triangles dropped, one input face per triangle);
//        other elements skipped.
//   OFF  [ST][C][N]OFF, vertex colors as 0..255 integers or 0..1 floats, face colors ignored.
//   STL  binary when the size is 84 + 50 n, else ASCII; exactly equal positions are welded in
//        order of first appearance.
//   glTF .glb / .gltf 2.0: the triangles of every primitive in scene order, node transforms
//        applied, COLOR_0 (linear → sRGB); see src/io/read_gltf.cpp.
// Colors are kept (in [0,1]) only when every vertex has one. Polygons are fan-triangulated
// (Mesh::add_face). Degenerate faces and isolated vertices are kept.
#pragma once

#include <string>

#include "polychrome/mesh.h"

namespace polychrome {

struct ReadOptions {
  /// Refuse files whose declared or parsed size would need more memory than this (bytes);
  /// the file's own bytes count too.
  size_t max_memory_bytes = size_t(16) << 30;
};

/// Reads a mesh by extension (.obj .ply .off .stl .gltf .glb, case-insensitive). Throws InputError with
/// "<path>: <place>: <problem>" for anything malformed: empty or truncated files,
/// counts beyond what the file can hold, bad indices, NaN/Inf coordinates, no faces.
/// The place is "line N" (text formats), "header line N" / "header" (PLY header, counts,
/// whole-file problems), "element 'face' K" (PLY, K from 0) or "triangle K" (binary STL).
/// Counts are checked against the bytes that follow before anything is allocated.
Mesh read_mesh(const std::string& path, const ReadOptions& options = {});

/// The same, from bytes in memory; `name` only names the source in errors and picks the format
/// by its extension. (Used by the fuzzers and the server.)
Mesh read_mesh_from_memory(const std::string& bytes, const std::string& name, const ReadOptions& options = {});

}  // namespace polychrome
