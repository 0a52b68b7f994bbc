// Shared body of the mesh reader fuzzers: read the bytes as a file named `name`; an InputError
// is the expected way to refuse, anything else (another exception, a sanitizer report, a
// broken invariant below) is a bug. Accepted meshes must also survive a write / read cycle.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "polychrome/error.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"

namespace polychrome::fuzz {

[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "invariant broken: %s\n", what);
  std::abort();
}

inline void check_mesh(const Mesh& m) {
  const int nv = m.num_vertices();
  if (m.num_faces() <= 0) broken("accepted a mesh without faces");
  if (m.face_offsets.front() != 0 || m.face_offsets.back() != static_cast<int>(m.face_vertices.size()))
    broken("face offsets");
  for (int f = 0; f < m.num_faces(); ++f)
    if (m.face_size(f) < 3) broken("face with fewer than 3 vertices");
  for (int id : m.face_vertices)
    if (id < 0 || id >= nv) broken("face vertex out of range");
  if (m.triangle_face.size() != m.triangles.size()) broken("triangle_face size");
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    for (int id : m.triangles[t])
      if (id < 0 || id >= nv) broken("triangle vertex out of range");
    if (m.triangle_face[t] < 0 || m.triangle_face[t] >= m.num_faces()) broken("triangle_face out of range");
  }
  for (const Vec3& p : m.positions)
    if (!p.allFinite()) broken("non-finite position");
  if (m.colors) {
    if (static_cast<int>(m.colors->size()) != nv) broken("color count");
    for (const Vec3& c : *m.colors)
      if (!(c.minCoeff() >= 0.0 && c.maxCoeff() <= 1.0)) broken("color outside [0,1]");
  }
}

/// Written as OBJ (exact) and PLY (float), the mesh reads back with the same faces.
inline void check_round_trip(const Mesh& m) {
  int largest = 0;
  for (int f = 0; f < m.num_faces(); ++f) largest = std::max(largest, m.face_size(f));
  if (largest > m.num_vertices()) return;  // PLY refuses faces longer than the vertex count
  for (const char* format : {"obj", "ply", "off"}) {
    Mesh r;
    try {
      r = read_mesh_from_memory(write_mesh_to_string(format, m, nullptr), std::string("round-trip.") + format);
    } catch (const InputError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      broken("a written mesh does not read back");
    }
    if (r.face_vertices != m.face_vertices || r.face_offsets != m.face_offsets) broken("round trip changed the faces");
    if (r.num_vertices() != m.num_vertices()) broken("round trip changed the vertex count");
    if (std::string(format) != "ply")
      for (int v = 0; v < m.num_vertices(); ++v)
        if (r.positions[v] != m.positions[v]) broken("text round trip changed a position");
  }
}

/// The GLB container is well formed: magic, version, total length, 4-byte aligned chunks.
inline void check_glb(const Mesh& m) {
  std::string glb;
  try {
    glb = write_mesh_to_string("glb", m, nullptr);
  } catch (const InputError&) {
    return;  // coordinates beyond float range: refused by design
  }
  const auto u32 = [&](size_t at) {
    uint32_t v = 0;
    if (at + 4 <= glb.size()) std::memcpy(&v, glb.data() + at, 4);
    return v;
  };
  if (glb.size() < 28 || glb.compare(0, 4, "glTF") != 0 || u32(4) != 2 || u32(8) != glb.size()) broken("GLB header");
  const uint32_t json = u32(12);
  if (json % 4 != 0 || 20 + json + 8 > glb.size() || u32(20 + json) % 4 != 0 ||
      20 + json + 8 + u32(20 + json) != glb.size())
    broken("GLB chunks");
}

inline int fuzz_read(const uint8_t* data, size_t size, const char* name) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  Mesh m;
  try {
    m = read_mesh_from_memory(bytes, name);
  } catch (const InputError& e) {
    const std::string msg = e.what();
    if (msg.rfind(std::string(name) + ": ", 0) != 0 || msg.find('\n') != std::string::npos)
      broken("InputError message is not one line starting with the file name");
    return 0;
  }
  check_mesh(m);
  check_round_trip(m);
  check_glb(m);
  return 0;
}

}  // namespace polychrome::fuzz
