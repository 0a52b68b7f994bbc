// polychrome — mesh readers: OBJ, PLY (ASCII / binary LE / BE, face lists or tristrips),
// OFF / COFF, STL (ASCII / binary, vertices welded). Vertex and face order are kept.
#pragma once

#include <string>

#include "polychrome/mesh.h"

namespace polychrome {

struct ReadOptions {
  /// Refuse files whose declared or parsed size would need more memory than this (bytes).
  size_t max_memory_bytes = size_t(16) << 30;
};

/// Reads a mesh by extension (.obj .ply .off .stl, case-insensitive). Throws InputError with
/// "<path>: <line N | element>: <problem>" for anything malformed: empty or truncated files,
/// counts beyond what the file can hold, bad indices, NaN/Inf coordinates, no faces.
Mesh read_mesh(const std::string& path, const ReadOptions& options = {});

/// The same, from bytes in memory; `name` only names the source in errors and picks the format
/// by its extension. (Used by the fuzzers and the server.)
Mesh read_mesh_from_memory(const std::string& bytes, const std::string& name, const ReadOptions& options = {});

}  // namespace polychrome
