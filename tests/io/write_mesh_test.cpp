#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io_test_util.h"
#include "polychrome/io/read_mesh.h"
#include "polychrome/io/write_mesh.h"
#include "test_support.h"

using namespace polychrome;
namespace fs = std::filesystem;

namespace {

/// A mesh with a triangle, a quad, a pentagon, a degenerate triangle and an isolated vertex;
/// coordinates with many significant digits.
Mesh polygon_mesh() {
  Mesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1000.0, 1000.0);
  for (int v = 0; v < 9; ++v) m.positions.emplace_back(u(rng), u(rng), u(rng) * 1e-3);
  m.add_face({0, 1, 2});
  m.add_face({1, 3, 4, 2});
  m.add_face({4, 3, 5, 6, 7});
  m.add_face({0, 0, 1});
  return m;  // vertex 8 is isolated
}

std::vector<Vec3> some_colors(int n) {
  std::vector<Vec3> c;
  for (int v = 0; v < n; ++v) c.emplace_back(v / double(n), 1.0 - v / double(n), (v % 3) / 2.0);
  return c;
}

void expect_same_faces(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.face_offsets, b.face_offsets);
  EXPECT_EQ(a.face_vertices, b.face_vertices);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.triangle_face, b.triangle_face);
}

std::vector<std::string> dir_entries(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  return out;
}

}  // namespace

TEST(WriteMesh, ObjRoundTripIsExactWithPolygonsAndColors) {
  const Mesh m = polygon_mesh();
  const auto colors = some_colors(m.num_vertices());
  const std::string dir = test::temp_dir(), path = dir + "/m.obj";
  write_mesh(path, m, &colors);
  const Mesh r = read_mesh(path);
  ASSERT_EQ(r.num_vertices(), m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(r.positions[v], m.positions[v]) << v;  // bit-exact doubles
  expect_same_faces(m, r);
  ASSERT_TRUE(r.colors.has_value());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LT(((*r.colors)[v] - colors[v]).norm(), 1e-5);
}

TEST(WriteMesh, OffRoundTripKeepsPolygonsAndColorsTo8Bits) {
  const Mesh m = polygon_mesh();
  const auto colors = some_colors(m.num_vertices());
  const std::string path = test::temp_dir() + "/m.off";
  write_mesh(path, m, &colors);
  EXPECT_EQ(test::read_text(path).substr(0, 5), "COFF\n");
  const Mesh r = read_mesh(path);
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(r.positions[v], m.positions[v]);
  expect_same_faces(m, r);
  ASSERT_TRUE(r.colors.has_value());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LE(((*r.colors)[v] - colors[v]).cwiseAbs().maxCoeff(), 0.5 / 255 + 1e-12);
}

TEST(WriteMesh, PlyRoundTripAtFloatPrecision) {
  const Mesh m = polygon_mesh();
  const auto colors = some_colors(m.num_vertices());
  const std::string path = test::temp_dir() + "/m.ply";
  write_mesh(path, m, &colors);
  const std::string bytes = test::read_text(path);
  EXPECT_NE(bytes.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(bytes.find("property list uchar int vertex_indices\n"), std::string::npos);
  const Mesh r = read_mesh(path);
  ASSERT_EQ(r.num_vertices(), m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(r.positions[v][k], static_cast<double>(static_cast<float>(m.positions[v][k])));
  expect_same_faces(m, r);
  ASSERT_TRUE(r.colors.has_value());
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_LE(((*r.colors)[v] - colors[v]).cwiseAbs().maxCoeff(), 0.5 / 255 + 1e-12);
}

TEST(WriteMesh, PlyFacesOverTwoHundredFiftyFiveVertices) {
  Mesh m;
  std::vector<int> ring;
  for (int v = 0; v < 300; ++v) {
    m.positions.emplace_back(std::cos(v * 0.02), std::sin(v * 0.02), 0.0);
    ring.push_back(v);
  }
  m.add_face(ring.data(), 300);
  const std::string path = test::temp_dir() + "/big.ply";
  write_mesh(path, m);
  const Mesh r = read_mesh(path);
  ASSERT_EQ(r.num_faces(), 1);
  EXPECT_EQ(r.face_size(0), 300);
  EXPECT_EQ(r.num_triangles(), 298);
}

TEST(WriteMesh, PlyKeepsCoordinatesBeyondFloatRange) {
  // Found by fuzz_off: 7.7e79 is a fine double but inf as a float; PLY switches to doubles.
  Mesh m = polygon_mesh();
  m.positions[1].z() = 7.7e79;
  const Mesh r = read_mesh_from_memory(write_mesh_to_string("ply", m, nullptr), "wide.ply");
  for (int v = 0; v < m.num_vertices(); ++v) EXPECT_EQ(r.positions[v], m.positions[v]);
  EXPECT_THROW(write_mesh_to_string("glb", m, nullptr), InputError);
}

TEST(WriteMesh, NoColorsWritesPlainFormats) {
  const Mesh m = polygon_mesh();
  const std::string dir = test::temp_dir();
  write_mesh(dir + "/a.ply", m);
  write_mesh(dir + "/a.obj", m);
  write_mesh(dir + "/a.off", m);
  EXPECT_EQ(test::read_text(dir + "/a.ply").find("red"), std::string::npos);
  EXPECT_EQ(test::read_text(dir + "/a.off").substr(0, 4), "OFF\n");
  for (const char* f : {"/a.ply", "/a.obj", "/a.off"}) {
    const Mesh r = read_mesh(dir + f);
    EXPECT_FALSE(r.colors.has_value()) << f;
    expect_same_faces(m, r);
  }
  // An OBJ vertex line without colors has exactly 4 words.
  const std::string obj = test::read_text(dir + "/a.obj");
  const size_t v = obj.find("\nv ") + 1, e = obj.find('\n', v);
  const std::string line = obj.substr(v, e - v);
  EXPECT_EQ(std::count(line.begin(), line.end(), ' '), 3) << line;
}

TEST(WriteMesh, MeshColorsAreUsedWhenNoneAreGiven) {
  Mesh m = polygon_mesh();
  m.colors = some_colors(m.num_vertices());
  const std::string path = test::temp_dir() + "/own.ply";
  write_mesh(path, m);
  const Mesh r = read_mesh(path);
  ASSERT_TRUE(r.colors.has_value());
  EXPECT_LE(((*r.colors)[3] - (*m.colors)[3]).cwiseAbs().maxCoeff(), 0.5 / 255 + 1e-12);
}

TEST(WriteMesh, ToStringMatchesTheFile) {
  const Mesh m = polygon_mesh();
  const auto colors = some_colors(m.num_vertices());
  const std::string dir = test::temp_dir();
  for (const char* fmt : {"ply", "obj", "off", "glb"}) {
    const std::string path = dir + "/s." + fmt;
    write_mesh(path, m, &colors);
    EXPECT_EQ(write_mesh_to_string(fmt, m, &colors), test::read_text(path)) << fmt;
  }
  EXPECT_THROW(write_mesh_to_string("xyz", m, nullptr), InputError);
  // The PLY string reads back.
  const Mesh r = read_mesh_from_memory(write_mesh_to_string("ply", m, nullptr), "mem.ply");
  expect_same_faces(m, r);
}

TEST(WriteMesh, WrongColorCountIsRefusedAndWritesNothing) {
  const Mesh m = polygon_mesh();
  const auto colors = some_colors(3);
  const std::string dir = test::temp_dir();
  EXPECT_THROW(write_mesh(dir + "/c.ply", m, &colors), InputError);
  EXPECT_TRUE(dir_entries(dir).empty());
}

namespace {

uint32_t u32(const std::string& s, size_t at) {
  uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

std::string base64_decode(const std::string& in) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    const int v = val(c);
    if (v < 0) break;
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xff));
    }
  }
  return out;
}

/// Checks a glTF document and its buffer against the mesh (spec: accessor counts, POSITION
/// min/max equal to the float data, index range, byte lengths within the buffer).
void check_gltf(const nlohmann::json& j, const std::string& bin, const Mesh& m, const std::vector<Vec3>& colors) {
  EXPECT_EQ(j["asset"]["version"], "2.0");
  ASSERT_EQ(j["meshes"].size(), 1u);
  ASSERT_EQ(j["nodes"].size(), 1u);
  ASSERT_EQ(j["scenes"].size(), 1u);
  EXPECT_EQ(j["scenes"][0]["nodes"][0], 0);
  EXPECT_EQ(j["nodes"][0]["mesh"], 0);
  const auto& prim = j["meshes"][0]["primitives"][0];
  EXPECT_EQ(prim.value("mode", 4), 4);
  const auto& acc = j["accessors"];
  const auto& views = j["bufferViews"];
  EXPECT_EQ(j["buffers"][0]["byteLength"].get<size_t>(), bin.size());
  for (const auto& v : views)
    EXPECT_LE(v.value("byteOffset", 0u) + v["byteLength"].get<size_t>(), bin.size());
  const auto data = [&](int accessor) {
    const auto& a = acc[accessor];
    const auto& v = views[a["bufferView"].get<int>()];
    return bin.data() + v.value("byteOffset", 0u) + a.value("byteOffset", 0u);
  };
  // POSITION: float VEC3 with exact min/max.
  const int ip = prim["attributes"]["POSITION"];
  ASSERT_EQ(acc[ip]["componentType"], 5126);
  ASSERT_EQ(acc[ip]["type"], "VEC3");
  ASSERT_EQ(acc[ip]["count"], m.num_vertices());
  std::vector<float> p(3 * m.num_vertices());
  std::memcpy(p.data(), data(ip), p.size() * 4);
  for (int k = 0; k < 3; ++k) {
    float lo = p[k], hi = p[k];
    for (int v = 0; v < m.num_vertices(); ++v) {
      EXPECT_EQ(p[3 * v + k], static_cast<float>(m.positions[v][k]));
      lo = std::min(lo, p[3 * v + k]);
      hi = std::max(hi, p[3 * v + k]);
    }
    EXPECT_EQ(acc[ip]["min"][k].get<double>(), static_cast<double>(lo));
    EXPECT_EQ(acc[ip]["max"][k].get<double>(), static_cast<double>(hi));
  }
  // COLOR_0: linear values of the sRGB colors.
  const int ic = prim["attributes"]["COLOR_0"];
  ASSERT_EQ(acc[ic]["componentType"], 5126);
  std::vector<float> c(3 * m.num_vertices());
  std::memcpy(c.data(), data(ic), c.size() * 4);
  for (int v = 0; v < m.num_vertices(); ++v)
    for (int k = 0; k < 3; ++k) {
      const double s = colors[v][k];
      const double lin = s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
      EXPECT_NEAR(c[3 * v + k], lin, 1e-6);
    }
  // Indices: uint32, the triangulation.
  const int ii = prim["indices"];
  ASSERT_EQ(acc[ii]["componentType"], 5125);
  ASSERT_EQ(acc[ii]["count"], 3 * m.num_triangles());
  std::vector<uint32_t> idx(3 * m.num_triangles());
  std::memcpy(idx.data(), data(ii), idx.size() * 4);
  for (int t = 0; t < m.num_triangles(); ++t)
    for (int k = 0; k < 3; ++k) EXPECT_EQ(idx[3 * t + k], static_cast<uint32_t>(m.triangles[t][k]));
  // A non-metallic material, so the vertex colors show.
  EXPECT_EQ(j["materials"][0]["pbrMetallicRoughness"]["metallicFactor"], 0.0);
}

}  // namespace

TEST(WriteMesh, GlbContainerAndContents) {
  const Mesh m = polygon_mesh();
  const auto colors = some_colors(m.num_vertices());
  const std::string path = test::temp_dir() + "/m.glb";
  write_mesh(path, m, &colors);
  const std::string glb = test::read_text(path);
  ASSERT_GE(glb.size(), 28u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_EQ(u32(glb, 4), 2u);
  EXPECT_EQ(u32(glb, 8), glb.size());
  const uint32_t json_len = u32(glb, 12);
  EXPECT_EQ(u32(glb, 16), 0x4E4F534Au);
  EXPECT_EQ(json_len % 4, 0u);
  const size_t bin_at = 20 + json_len;
  ASSERT_LE(bin_at + 8, glb.size());
  const uint32_t bin_len = u32(glb, bin_at);
  EXPECT_EQ(u32(glb, bin_at + 4), 0x004E4942u);
  EXPECT_EQ(bin_len % 4, 0u);
  EXPECT_EQ(bin_at + 8 + bin_len, glb.size());
  const nlohmann::json j = nlohmann::json::parse(glb.substr(20, json_len));
  EXPECT_FALSE(j["buffers"][0].contains("uri"));
  check_gltf(j, glb.substr(bin_at + 8, j["buffers"][0]["byteLength"].get<size_t>()), m, colors);
}

TEST(WriteMesh, GltfWithDataUri) {
  const Mesh m = polygon_mesh();
  const auto colors = some_colors(m.num_vertices());
  const std::string path = test::temp_dir() + "/m.gltf";
  write_mesh(path, m, &colors);
  const nlohmann::json j = nlohmann::json::parse(test::read_text(path));
  const std::string uri = j["buffers"][0]["uri"];
  const std::string prefix = "data:application/octet-stream;base64,";
  ASSERT_EQ(uri.rfind(prefix, 0), 0u);
  check_gltf(j, base64_decode(uri.substr(prefix.size())), m, colors);
}

TEST(WriteMesh, GltfRefusesAMeshWithoutTriangles) {
  Mesh m;
  m.positions.emplace_back(0, 0, 0);
  const std::string dir = test::temp_dir();
  EXPECT_THROW(write_mesh(dir + "/e.glb", m), InputError);
  EXPECT_THROW(write_mesh_to_string("glb", m, nullptr), InputError);
  EXPECT_TRUE(dir_entries(dir).empty());
}

TEST(WriteMesh, Labels) {
  const std::string path = test::temp_dir() + "/l.seg";
  write_labels(path, {0, 3, -1, 12});
  EXPECT_EQ(test::read_text(path), "0\n3\n-1\n12\n");
}

TEST(AtomicWrite, ThrowingBodyLeavesNoFileAndNoTemporary) {
  const std::string dir = test::temp_dir(), path = dir + "/out.ply";
  EXPECT_THROW(atomic_write(path,
                            [](std::ostream& os) {
                              os << std::string(200000, 'x');  // more than one buffer: bytes hit the temp file
                              throw std::runtime_error("mid-way");
                            }),
               std::runtime_error);
  EXPECT_TRUE(dir_entries(dir).empty());
}

TEST(AtomicWrite, FailureKeepsTheOldFile) {
  const std::string dir = test::temp_dir(), path = dir + "/keep.txt";
  test::write_text(path, "old");
  EXPECT_THROW(atomic_write(path, [](std::ostream& os) { os << "new"; throw std::runtime_error("no"); }), std::runtime_error);
  EXPECT_EQ(test::read_text(path), "old");
  atomic_write(path, [](std::ostream& os) { os << "new"; });
  EXPECT_EQ(test::read_text(path), "new");
  EXPECT_EQ(dir_entries(dir).size(), 1u);
}

TEST(AtomicWrite, UnwritableTargetIsAnOutputErrorNamingThePath) {
  const std::string path = test::temp_dir() + "/missing/dir/out.obj";
  try {
    write_mesh(path, polygon_mesh());
    FAIL() << "no error";
  } catch (const OutputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": cannot write: No such file or directory");
  }
  // A directory in the way of the rename.
  const std::string dir = test::temp_dir();
  fs::create_directory(dir + "/taken.obj");
  fs::create_directory(dir + "/taken.obj/inside");
  EXPECT_THROW(write_mesh(dir + "/taken.obj", polygon_mesh()), OutputError);
  EXPECT_EQ(dir_entries(dir).size(), 1u);  // only the directory, no temporary
}
