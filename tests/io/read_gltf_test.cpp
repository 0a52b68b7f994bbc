// The glTF 2.0 reader: round trips through polychrome's own writer, hand-made files with
// transforms, strips, external buffers and byte indices, and refusals.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <Eigen/Geometry>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io_test_util.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace polychrome {
namespace {

std::string base64(const std::string& bytes) {
  static const char* a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = uint8_t(bytes[i]) << 16 | uint8_t(bytes[i + 1]) << 8 | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += a[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = uint8_t(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= uint8_t(bytes[i + 1]) << 8;
    out += a[(v >> 18) & 63];
    out += a[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? a[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

/// A unit square in z = 0 as 4 float positions, plus `indices` bytes: one buffer.
struct Square {
  std::string bin;
  json doc;
};

Square square(const std::string& indices, int index_type, int index_count, int mode) {
  Square s;
  for (float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f}) test::put(s.bin, v);
  s.bin += indices;
  while (s.bin.size() % 4) s.bin += '\0';
  s.doc = {{"asset", {{"version", "2.0"}}},
           {"buffers", {{{"byteLength", s.bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(s.bin)}}}},
           {"bufferViews", {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
                            {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", indices.size()}}}},
           {"accessors", {{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
                          {{"bufferView", 1}, {"componentType", index_type}, {"count", index_count}, {"type", "SCALAR"}}}},
           {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"mode", mode}}}}}}}};
  return s;
}

TEST(ReadGltf, RoundTripThroughOurWriterKeepsOrderAndColors) {
  Mesh m = test::torus(2, 0.5, 12, 8);
  std::vector<Vec3> colors(m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) colors[v] = Vec3((v % 7) / 6.0, (v % 5) / 4.0, (v % 3) / 2.0);
  const fs::path dir = fs::temp_directory_path() / "polychrome_gltf_test";
  fs::create_directories(dir);
  for (const char* ext : {".glb", ".gltf"}) {
    const std::string path = (dir / (std::string("torus") + ext)).string();
    write_mesh(path, m, &colors);
    Mesh r = read_mesh(path);
    ASSERT_EQ(r.num_vertices(), m.num_vertices()) << ext;
    ASSERT_EQ(r.triangles, m.triangles) << ext;
    ASSERT_TRUE(r.colors.has_value()) << ext;
    for (int v = 0; v < m.num_vertices(); ++v) {
      EXPECT_LT((r.positions[v] - m.positions[v]).norm(), 1e-6) << ext;  // float32 in the file
      EXPECT_LT(((*r.colors)[v] - colors[v]).cwiseAbs().maxCoeff(), 0.5 / 255) << ext;
    }
  }
  fs::remove_all(dir);
}

TEST(ReadGltf, ByteIndicesStripsAndNodeTransforms) {
  // A strip 0 1 3 2 over the square: two triangles, the odd one with its corners swapped so that
  // both face +z.
  Square strip = square(std::string{0, 1, 3, 2}, 5121, 4, 5);
  Mesh q = read_mesh_from_memory(strip.doc.dump(), "strip.gltf");
  ASSERT_EQ(q.num_triangles(), 2);
  for (const Tri& t : q.triangles)
    EXPECT_GT((q.positions[t[1]] - q.positions[t[0]]).cross(q.positions[t[2]] - q.positions[t[0]]).z(), 0);
  // A repeated index (a join between strips) adds no triangle.
  std::string idx = {0, 1, 3, 3, 2};
  Square s = square(idx, 5121, 5, 5);
  s.doc["nodes"] = {{{"children", {1}}, {"translation", {10, 0, 0}}}, {{"mesh", 0}, {"scale", {2, 2, 2}}}};
  s.doc["scenes"] = {{{"nodes", {0}}}};
  s.doc["scene"] = 0;
  Mesh m = read_mesh_from_memory(s.doc.dump(), "square.gltf");
  ASSERT_EQ(m.num_vertices(), 4);
  EXPECT_FALSE(m.colors.has_value());
  // Scaled by 2, then moved by +10 in x.
  EXPECT_NEAR(m.positions[2].x(), 12.0, 1e-12);
  EXPECT_NEAR(m.positions[2].y(), 2.0, 1e-12);
  int valid = 0;
  for (const Tri& t : m.triangles) {
    const Vec3 n = (m.positions[t[1]] - m.positions[t[0]]).cross(m.positions[t[2]] - m.positions[t[0]]);
    EXPECT_GT(n.z(), 0) << "strip triangle facing -z";
    ++valid;
  }
  // Triangles of 0 1 3 3 2: (0,1,3) kept, (1,3,3) and (3,3,2) dropped as joins.
  EXPECT_EQ(valid, 1);
  // A mesh used by two nodes appears twice.
  s.doc["scenes"] = {{{"nodes", {0, 1}}}};
  EXPECT_EQ(read_mesh_from_memory(s.doc.dump(), "square.gltf").num_vertices(), 8);
}

TEST(ReadGltf, GlbBinChunkAndGltfFileBuffer) {
  std::string idx;
  for (uint16_t i : {0, 1, 2, 0, 2, 3}) test::put(idx, i);
  Square s = square(idx, 5123, 6, 4);
  // As a .gltf with the buffer in a file beside it.
  const fs::path dir = fs::temp_directory_path() / "polychrome_gltf_ext";
  fs::create_directories(dir);
  std::ofstream(dir / "square.bin", std::ios::binary) << s.bin;
  json d = s.doc;
  d["buffers"][0]["uri"] = "square.bin";
  const std::string text = d.dump();
  std::ofstream(dir / "square.gltf") << text;
  Mesh a = read_mesh((dir / "square.gltf").string());
  EXPECT_EQ(a.num_triangles(), 2);
  EXPECT_NE(test::read_error(text, "/nonexistent/square.gltf").find("cannot open buffer file"), std::string::npos);
  fs::remove_all(dir);
  // As a .glb: the JSON chunk without a uri, the BIN chunk after it.
  json g = s.doc;
  g["buffers"][0].erase("uri");
  std::string js = g.dump();
  while (js.size() % 4) js += ' ';
  std::string glb;
  test::put(glb, uint32_t(0x46546C67));
  test::put(glb, uint32_t(2));
  test::put(glb, uint32_t(12 + 8 + js.size() + 8 + s.bin.size()));
  test::put(glb, uint32_t(js.size()));
  test::put(glb, uint32_t(0x4E4F534A));
  glb += js;
  test::put(glb, uint32_t(s.bin.size()));
  test::put(glb, uint32_t(0x004E4942));
  glb += s.bin;
  Mesh b = read_mesh_from_memory(glb, "square.glb");
  EXPECT_EQ(b.triangles, a.triangles);
  EXPECT_NE(test::read_error(glb.substr(0, glb.size() - 8), "cut.glb").find("beyond the file"), std::string::npos);
}

TEST(ReadGltf, RefusesBrokenFilesWithAPlace) {
  std::string idx = {0, 1, 2, 0, 2, 9};  // 9: out of range
  Square s = square(idx, 5121, 6, 4);
  auto error = [](const json& d) { return test::read_error(d.dump(), "bad.gltf"); };
  std::string e = error(s.doc);
  EXPECT_NE(e.find("bad.gltf: meshes[0].primitives[0]: index 9 at 5 out of range (4 vertices)"), std::string::npos) << e;
  json d = s.doc;
  d["accessors"][0]["count"] = 5;  // past its bufferView
  EXPECT_NE(error(d).find("run past the end of their bufferView"), std::string::npos) << error(d);
  d = s.doc;
  d["accessors"][0]["sparse"] = json::object();
  EXPECT_NE(error(d).find("sparse accessors are not supported"), std::string::npos);
  d = s.doc;
  d["asset"]["version"] = "1.0";
  EXPECT_NE(error(d).find("only 2.x"), std::string::npos);
  d = s.doc;
  d["buffers"][0]["uri"] = "data:application/octet-stream;base64,@@@@";
  EXPECT_NE(error(d).find("invalid base64"), std::string::npos);
  d["buffers"][0]["uri"] = "/etc/passwd";
  EXPECT_NE(error(d).find("not a relative file name"), std::string::npos);
  d["buffers"][0]["uri"] = "https://example.com/a.bin";
  EXPECT_NE(error(d).find("not a relative file name"), std::string::npos);
  d = s.doc;
  d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 7;
  EXPECT_NE(error(d).find("POSITION: index 7 out of range"), std::string::npos) << error(d);
  d = s.doc;
  d["nodes"] = {{{"children", {0}}}};  // a cycle
  d["scenes"] = {{{"nodes", {0}}}};
  EXPECT_NE(error(d).find("nested deeper"), std::string::npos);
  EXPECT_NE(test::read_error("{not json", "x.gltf").find("x.gltf: JSON: not valid JSON"), std::string::npos);
  EXPECT_NE(test::read_error("glTF\x02", "x.glb").find("truncated GLB header"), std::string::npos);
  // Points only: no faces.
  d = s.doc;
  d["meshes"][0]["primitives"][0]["mode"] = 0;
  EXPECT_NE(error(d).find("no faces"), std::string::npos);
}

}  // namespace
}  // namespace polychrome
