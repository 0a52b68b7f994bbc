// polychrome — glTF 2.0 writers: .glb (binary container) and .gltf (JSON, base64 data URI).
//
// One scene → one node → one mesh with one triangle primitive:
//   POSITION  float VEC3 with min/max (required by the spec for POSITION)
//   COLOR_0   float VEC3 — glTF vertex colors are *linear*, so the [0,1] sRGB-encoded colors
//             polychrome works in are decoded first (IEC 61966-2-1):
//             c ≤ 0.04045 ? c/12.92 : ((c + 0.055)/1.055)^2.4
//   indices   uint32 SCALAR, the triangulation (glTF has no polygons)
// and a non-metallic material so viewers show the vertex colors instead of a dark metal
// (the spec's default material has metallicFactor 1).
// The buffer is [positions | colors | indices], each part 4-byte aligned.
// With regions (write_mesh_regions): one primitive and one material per region present (the
// region's color as baseColorFactor, linear), the triangles of each region in their order, and
// no COLOR_0 (glTF multiplies it into the material color).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include <nlohmann/json.hpp>

#include "mesh_writers.h"
#include "polychrome/error.h"
#include "polychrome/io/write_mesh.h"

namespace polychrome::io_detail {
namespace {

double srgb_to_linear(double c) {
  if (!(c > 0.0)) return 0.0;
  if (c >= 1.0) return 1.0;
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

template <typename T>
void put(std::string& buf, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
  buf.append(reinterpret_cast<const char*>(b), sizeof(T));
}

struct Gltf {
  nlohmann::json json;
  std::string bin;
};

Gltf build(const Mesh& mesh, const std::vector<Vec3>* colors, const FaceRegions* regions) {
  if (regions) colors = nullptr;
  const size_t nv = mesh.positions.size(), nt = mesh.triangles.size();
  if (nv == 0 || nt == 0) throw InputError("glTF", "mesh", "glTF needs at least one vertex and one triangle");
  if (nv > std::numeric_limits<uint32_t>::max()) throw InputError("glTF", "mesh", "too many vertices for 32-bit indices");
  Gltf g;
  g.bin.reserve(nv * 12 * (colors ? 2 : 1) + nt * 12);
  float lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = std::numeric_limits<float>::infinity(), hi[k] = -lo[k];
  for (const Vec3& p : mesh.positions)
    for (int k = 0; k < 3; ++k) {
      const float f = static_cast<float>(p[k]);
      lo[k] = std::min(lo[k], f);
      hi[k] = std::max(hi[k], f);
      put(g.bin, f);
    }
  const size_t positions_bytes = g.bin.size();
  size_t colors_bytes = 0;
  if (colors) {
    for (const Vec3& c : *colors)
      for (int k = 0; k < 3; ++k) put(g.bin, static_cast<float>(srgb_to_linear(c[k])));
    colors_bytes = g.bin.size() - positions_bytes;
  }
  // Index ranges: one for everything, or one per region (labels 0..K-1, then -1).
  struct Part {
    int label;
    size_t offset, bytes, count;
  };
  std::vector<Part> parts;
  if (!regions) {
    const size_t off = g.bin.size();
    for (const Tri& t : mesh.triangles)
      for (int id : t) put(g.bin, static_cast<uint32_t>(id));
    parts.push_back({-2, off, g.bin.size() - off, 3 * nt});
  } else {
    const int K = static_cast<int>(regions->label_colors.size());
    std::vector<std::vector<int>> by_label(K + 1);
    for (size_t t = 0; t < nt; ++t) {
      const int l = regions->face_labels[mesh.triangle_face[t]];
      by_label[l >= 0 ? l : K].push_back(static_cast<int>(t));
    }
    for (int k = 0; k <= K; ++k) {
      if (by_label[k].empty()) continue;
      const size_t off = g.bin.size();
      for (int t : by_label[k])
        for (int id : mesh.triangles[t]) put(g.bin, static_cast<uint32_t>(id));
      parts.push_back({k < K ? k : -1, off, g.bin.size() - off, 3 * by_label[k].size()});
    }
  }

  using nlohmann::json;
  json views = json::array(), accessors = json::array();
  views.push_back({{"buffer", 0}, {"byteOffset", 0}, {"byteLength", positions_bytes}, {"target", 34962}});
  accessors.push_back({{"bufferView", 0}, {"componentType", 5126}, {"count", nv}, {"type", "VEC3"},
                       {"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}});
  json attributes = {{"POSITION", 0}};
  if (colors) {
    views.push_back({{"buffer", 0}, {"byteOffset", positions_bytes}, {"byteLength", colors_bytes}, {"target", 34962}});
    accessors.push_back({{"bufferView", 1}, {"componentType", 5126}, {"count", nv}, {"type", "VEC3"}});
    attributes["COLOR_0"] = 1;
  }
  json materials = json::array(), primitives = json::array();
  const auto material = [&](const Vec3& c, const std::string& name) {
    materials.push_back({{"name", name},
                         {"pbrMetallicRoughness", {{"baseColorFactor", {srgb_to_linear(c[0]), srgb_to_linear(c[1]), srgb_to_linear(c[2]), 1.0}},
                                                   {"metallicFactor", 0.0},
                                                   {"roughnessFactor", 1.0}}},
                         {"doubleSided", true}});
    return static_cast<int>(materials.size()) - 1;
  };
  for (const Part& part : parts) {
    const int view = static_cast<int>(views.size());
    views.push_back({{"buffer", 0}, {"byteOffset", part.offset}, {"byteLength", part.bytes}, {"target", 34963}});
    accessors.push_back({{"bufferView", view}, {"componentType", 5125}, {"count", part.count}, {"type", "SCALAR"}});
    int mat;
    if (part.label == -2) mat = material(Vec3(1, 1, 1), "polychrome");
    else if (part.label == -1) mat = material(regions->unlabeled_color, "region_none");
    else mat = material(regions->label_colors[part.label], "region_" + std::to_string(part.label));
    primitives.push_back({{"attributes", attributes},
                          {"indices", static_cast<int>(accessors.size()) - 1},
                          {"material", mat},
                          {"mode", 4}});
  }
  if (parts.size() == 1 && parts[0].label == -2) materials[0].erase("name");  // the plain output as before

  g.json = {
      {"asset", {{"version", "2.0"}, {"generator", "polychrome"}}},
      {"scene", 0},
      {"scenes", json::array({{{"nodes", {0}}}})},
      {"nodes", json::array({{{"mesh", 0}}})},
      {"materials", materials},
      {"meshes", json::array({{{"primitives", primitives}}})},
      {"bufferViews", views},
      {"accessors", accessors},
      {"buffers", json::array({{{"byteLength", g.bin.size()}}})},
  };
  return g;
}

std::string base64(const std::string& in) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  const auto byte = [&](size_t k) { return static_cast<uint32_t>(static_cast<unsigned char>(in[k])); };
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v = (byte(i) << 16) | (byte(i + 1) << 8) | byte(i + 2);
    out += table[(v >> 18) & 63], out += table[(v >> 12) & 63], out += table[(v >> 6) & 63], out += table[v & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t v = byte(i) << 16;
    out += table[(v >> 18) & 63], out += table[(v >> 12) & 63], out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t v = (byte(i) << 16) | (byte(i + 1) << 8);
    out += table[(v >> 18) & 63], out += table[(v >> 12) & 63], out += table[(v >> 6) & 63], out += '=';
  }
  return out;
}

}  // namespace

void write_glb(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras) {
  Gltf g = build(mesh, colors, extras.regions);
  std::string json = g.json.dump();
  while (json.size() % 4) json.push_back(' ');   // JSON chunk: padded with spaces
  while (g.bin.size() % 4) g.bin.push_back('\0');  // BIN chunk: padded with zeros
  const uint64_t total = 12 + 8 + json.size() + 8 + g.bin.size();
  if (total > std::numeric_limits<uint32_t>::max()) throw InputError("glTF", "mesh", "too large for a GLB file (4 GiB)");
  std::string head;
  put(head, uint32_t{0x46546C67});  // "glTF"
  put(head, uint32_t{2});
  put(head, static_cast<uint32_t>(total));
  put(head, static_cast<uint32_t>(json.size()));
  put(head, uint32_t{0x4E4F534A});  // "JSON"
  os.write(head.data(), static_cast<std::streamsize>(head.size()));
  os.write(json.data(), static_cast<std::streamsize>(json.size()));
  head.clear();
  put(head, static_cast<uint32_t>(g.bin.size()));
  put(head, uint32_t{0x004E4942});  // "BIN\0"
  os.write(head.data(), static_cast<std::streamsize>(head.size()));
  os.write(g.bin.data(), static_cast<std::streamsize>(g.bin.size()));
}

void write_gltf(std::ostream& os, const Mesh& mesh, const std::vector<Vec3>* colors, const WriteExtras& extras) {
  Gltf g = build(mesh, colors, extras.regions);
  g.json["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(g.bin);
  const std::string json = g.json.dump(1);
  os.write(json.data(), static_cast<std::streamsize>(json.size()));
  os.put('\n');
}

}  // namespace polychrome::io_detail
