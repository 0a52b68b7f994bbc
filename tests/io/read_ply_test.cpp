#include <gtest/gtest.h>

#include "io_test_util.h"
#include "polychrome/io/read_mesh.h"
#include "test_support.h"

using namespace polychrome;
using test::put;

using test::face;

TEST(ReadPly, AsciiWithCommentsColorsPolygonAndSkippedElement) {
  const std::string text =
      "ply\n"
      "format ascii 1.0\n"
      "comment made by hand\n"
      "obj_info nothing\n"
      "element vertex 4\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property float confidence\n"
      "element face 2\n"
      "property list uchar int vertex_indices\n"
      "property int flags\n"
      "element edge 1\n"
      "property int vertex1\nproperty int vertex2\nproperty list uchar float extra\n"
      "end_header\n"
      "0 0 0 255 0 0 0.5\n"
      "1 0 0 0 255 0 0.5\n"
      "1 1 0 0 0 255 0.5\n"
      "0 1 0.25 51 102 153 0.5\n"
      "4 0 1 2 3 7\n"
      "3 0 2 3 8\n"
      "0 1 2 1.5 2.5\n";
  Mesh m = read_mesh_from_memory(text, "a.ply");
  ASSERT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(m.num_triangles(), 3);
  EXPECT_EQ(m.positions[3], Vec3(0, 1, 0.25));
  ASSERT_TRUE(m.colors.has_value());
  EXPECT_EQ((*m.colors)[0], Vec3(1, 0, 0));
  EXPECT_NEAR((*m.colors)[3].x(), 0.2, 1e-12);
  EXPECT_NEAR((*m.colors)[3].z(), 0.6, 1e-12);
}

namespace {
/// A binary PLY with every property type in the vertex, an unknown element with lists before
/// the faces, and `list <ct> <it> vertex_index` faces.
std::string binary_ply(bool big) {
  std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\n"
                  "element vertex 4\n"
                  "property int8 a\nproperty uint8 b\nproperty short c\nproperty ushort d\n"
                  "property double x\nproperty float32 y\nproperty float64 z\n"
                  "property int e\nproperty uint f\n"
                  "property float r\nproperty float g\nproperty float b\n"
                  "element junk 2\n"
                  "property list ushort double values\nproperty char tag\n"
                  "element face 2\n"
                  "property list uint16 uint32 vertex_index\n"
                  "end_header\n";
  const double xyz[4][3] = {{0, 0, 0}, {1.5, 0, 0}, {1.5, 2.25, 0}, {0, 2.25, -3}};
  for (int v = 0; v < 4; ++v) {
    put<int8_t>(s, -1, big);
    put<uint8_t>(s, 200, big);
    put<int16_t>(s, -300, big);
    put<uint16_t>(s, 60000, big);
    put<double>(s, xyz[v][0], big);
    put<float>(s, static_cast<float>(xyz[v][1]), big);
    put<double>(s, xyz[v][2], big);
    put<int32_t>(s, -7, big);
    put<uint32_t>(s, 4000000000u, big);
    put<float>(s, 0.25f * v, big);
    put<float>(s, 0.5f, big);
    put<float>(s, 1.0f, big);
  }
  for (int j = 0; j < 2; ++j) {
    put<uint16_t>(s, 3, big);
    for (int k = 0; k < 3; ++k) put<double>(s, k * 1.25, big);
    put<int8_t>(s, 'x', big);
  }
  put<uint16_t>(s, 4, big);
  for (uint32_t id : {0u, 1u, 2u, 3u}) put<uint32_t>(s, id, big);
  put<uint16_t>(s, 3, big);
  for (uint32_t id : {3u, 2u, 1u}) put<uint32_t>(s, id, big);
  return s;
}

void check_binary_ply(const Mesh& m) {
  ASSERT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.positions[1], Vec3(1.5, 0, 0));
  EXPECT_EQ(m.positions[3], Vec3(0, 2.25, -3));
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{3, 2, 1}));
  ASSERT_TRUE(m.colors.has_value());  // float r g b, taken as [0,1]
  EXPECT_EQ((*m.colors)[2], Vec3(0.5, 0.5, 1.0));
}
}  // namespace

TEST(ReadPly, BinaryLittleEndianAllTypes) { check_binary_ply(read_mesh_from_memory(binary_ply(false), "le.ply")); }

TEST(ReadPly, BinaryBigEndianAllTypes) { check_binary_ply(read_mesh_from_memory(binary_ply(true), "be.ply")); }

TEST(ReadPly, BigAndLittleEndianDifferOnlyInByteOrder) {
  // Reading the big-endian bytes as little endian must not give the same mesh (or must fail).
  std::string be = binary_ply(true);
  const std::string tag = "binary_big_endian";
  be.replace(be.find(tag), tag.size(), "binary_little_endian");
  const std::string msg = test::read_error(be, "swapped.ply");
  EXPECT_FALSE(msg.empty());
}

TEST(ReadPly, CrlfHeader) {
  std::string s = "ply\r\nformat binary_little_endian 1.0\r\nelement vertex 3\r\nproperty float x\r\n"
                  "property float y\r\nproperty float z\r\nelement face 1\r\nproperty list uchar int vertex_indices\r\n"
                  "end_header\r\n";
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) put(s, f);
  put<uint8_t>(s, 3);
  for (int id : {0, 1, 2}) put<int32_t>(s, id);
  Mesh m = read_mesh_from_memory(s, "crlf.ply");
  EXPECT_EQ(m.num_faces(), 1);
  EXPECT_EQ(m.positions[2], Vec3(0, 1, 0));
}

TEST(ReadPly, TristripsWithRestartAndDegenerateTriangle) {
  // Strip A: 0 1 2 3 4 → (0 1 2) (2 1 3) (2 3 4); -1 restarts; strip B: 5 6 6 7 → (5 6 6) is
  // degenerate (dropped), then (6 6 7) degenerate (dropped): nothing; strip C: 4 5 6 7 with an
  // odd second triangle (6 5 7).
  std::string s = "ply\nformat binary_little_endian 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
                  "property float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n";
  for (int v = 0; v < 8; ++v) {
    put<float>(s, static_cast<float>(v / 2));
    put<float>(s, static_cast<float>(v % 2));
    put<float>(s, 0.f);
  }
  const std::vector<int> strip = {0, 1, 2, 3, 4, -1, 5, 6, 6, 7, -1, 4, 5, 6, 7};
  put<int32_t>(s, static_cast<int32_t>(strip.size()));
  for (int id : strip) put<int32_t>(s, id);
  Mesh m = read_mesh_from_memory(s, "strips.ply");
  ASSERT_EQ(m.num_faces(), 5);
  const std::vector<std::vector<int>> want = {{0, 1, 2}, {2, 1, 3}, {2, 3, 4}, {4, 5, 6}, {6, 5, 7}};
  for (int f = 0; f < 5; ++f) EXPECT_EQ(face(m, f), want[f]) << "face " << f;
  EXPECT_EQ(m.num_triangles(), 5);
}

TEST(ReadPly, TristripParityContinuesAcrossDroppedDegenerates) {
  // 0 1 2 2 3 4: triangles (0 1 2) (2 1 2)x (2 2 3)x (2 3 4) → the 4th triangle (index 3, odd)
  // swaps its first two: (3 2 4).
  std::string s = "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                  "element tristrips 1\nproperty list int int vertex_indices\nend_header\n"
                  "0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 2 0\n6 0 1 2 2 3 4\n";
  Mesh m = read_mesh_from_memory(s, "parity.ply");
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{3, 2, 4}));
}

TEST(ReadPly, ColorPropertiesNamedRGB) {
  std::string s = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                  "property uchar r\nproperty uchar g\nproperty uchar b\n"
                  "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                  "0 0 0 0 0 0\n1 0 0 255 255 255\n0 1 0 0 51 0\n3 0 1 2\n";
  Mesh m = read_mesh_from_memory(s, "rgb.ply");
  ASSERT_TRUE(m.colors.has_value());
  EXPECT_EQ((*m.colors)[1], Vec3(1, 1, 1));
  EXPECT_NEAR((*m.colors)[2].y(), 0.2, 1e-12);
}

TEST(ReadPly, DegenerateFacesAndIsolatedVerticesAreKept) {
  std::string s = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                  "element face 2\nproperty list uchar int vertex_indices\nend_header\n"
                  "0 0 0\n1 0 0\n0 1 0\n5 5 5\n3 0 1 2\n3 0 0 1\n";
  Mesh m = read_mesh_from_memory(s, "deg.ply");
  EXPECT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(m.num_faces(), 2);
  EXPECT_EQ(face(m, 1), (std::vector<int>{0, 0, 1}));
}
