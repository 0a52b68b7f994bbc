#include <gtest/gtest.h>

#include "io_test_util.h"
#include "polychrome/io/read_mesh.h"
#include "test_support.h"

using namespace polychrome;
using test::put;

using test::face;

TEST(ReadOff, PlainWithCommentsAndPolygon) {
  Mesh m = read_mesh_from_memory(
      "OFF\n# comment\n5 2 0\n0 0 0\n1 0 0 # trailing\n1 1 0\n\n0 1 0\n2 2 2\n4 0 1 2 3\n3 1 4 2 255 0 0\n", "p.off");
  ASSERT_EQ(m.num_vertices(), 5);
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{1, 4, 2}));  // the face color is ignored
  EXPECT_EQ(m.num_triangles(), 3);
  EXPECT_FALSE(m.colors.has_value());
}

TEST(ReadOff, CountsOnTheKeywordLineAndNoKeyword) {
  Mesh a = read_mesh_from_memory("OFF 3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "a.off");
  EXPECT_EQ(a.num_faces(), 1);
  Mesh b = read_mesh_from_memory("3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "b.off");
  EXPECT_EQ(b.num_faces(), 1);
}

TEST(ReadOff, CoffIntegerAndFloatColors) {
  Mesh i = read_mesh_from_memory("COFF\n3 1 0\n0 0 0 255 0 0 255\n1 0 0 0 51 0 255\n0 1 0 0 0 255\n3 0 1 2\n", "i.off");
  ASSERT_TRUE(i.colors.has_value());
  EXPECT_EQ((*i.colors)[0], Vec3(1, 0, 0));
  EXPECT_NEAR((*i.colors)[1].y(), 0.2, 1e-12);
  EXPECT_EQ((*i.colors)[2], Vec3(0, 0, 1));
  Mesh f = read_mesh_from_memory("COFF\n3 1 0\n0 0 0 1.0 0 0 1\n1 0 0 0 0.5 0 1\n0 1 0 0 0 0.25\n3 0 1 2\n", "f.off");
  ASSERT_TRUE(f.colors.has_value());
  EXPECT_EQ((*f.colors)[0], Vec3(1, 0, 0));
  EXPECT_EQ((*f.colors)[1], Vec3(0, 0.5, 0));
  EXPECT_EQ((*f.colors)[2], Vec3(0, 0, 0.25));
}

TEST(ReadOff, NoffAndCnoffSkipNormals) {
  Mesh n = read_mesh_from_memory("NOFF\n3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0 1 2\n", "n.off");
  EXPECT_EQ(n.positions[1], Vec3(1, 0, 0));
  EXPECT_FALSE(n.colors.has_value());
  Mesh cn = read_mesh_from_memory("CNOFF\n3 1 0\n0 0 0 0 0 1 255 0 0 255\n1 0 0 0 0 1 0 255 0 255\n0 1 0 0 0 1 0 0 255 255\n3 0 1 2\n",
                                  "cn.off");
  ASSERT_TRUE(cn.colors.has_value());
  EXPECT_EQ((*cn.colors)[1], Vec3(0, 1, 0));
}

namespace {
std::string binary_stl(const std::vector<std::array<float, 9>>& tris, const std::string& header = "binary") {
  std::string s = header;
  s.resize(80, ' ');
  put<uint32_t>(s, static_cast<uint32_t>(tris.size()));
  for (const auto& t : tris) {
    for (int k = 0; k < 3; ++k) put<float>(s, 0.f);  // normal
    for (float f : t) put<float>(s, f);
    put<uint16_t>(s, 0);
  }
  return s;
}
}  // namespace

TEST(ReadStl, BinaryWeldsIdenticalVerticesInFirstAppearanceOrder) {
  // Two triangles of a unit square sharing an edge, plus a -0 that equals +0.
  const std::string s = binary_stl({{0, 0, 0, 1, 0, 0, 1, 1, 0}, {0, 0, -0.f, 1, 1, 0, 0, 1, 0}});
  Mesh m = read_mesh_from_memory(s, "sq.stl");
  ASSERT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(m.positions[3], Vec3(0, 1, 0));
}

TEST(ReadStl, BinaryStartingWithSolidIsDetectedBySize) {
  const std::string s = binary_stl({{0, 0, 0, 1, 0, 0, 0, 1, 0}}, "solid exported by a binary writer");
  Mesh m = read_mesh_from_memory(s, "solid.STL");
  EXPECT_EQ(m.num_vertices(), 3);
  EXPECT_EQ(m.num_faces(), 1);
}

TEST(ReadStl, AsciiWelds) {
  const std::string s =
      "solid sq\n"
      "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 0 0\n      vertex 1 1 0\n"
      "    endloop\n  endfacet\n"
      "  facet normal 0 0 1\n    outer loop\n      vertex 0 0 0\n      vertex 1 1 0\n      vertex 0 1 0\n"
      "    endloop\n  endfacet\n"
      "endsolid sq\n";
  Mesh m = read_mesh_from_memory(s, "sq.stl");
  ASSERT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(face(m, 1), (std::vector<int>{0, 2, 3}));
  // Two solids in one file are read one after the other.
  Mesh two = read_mesh_from_memory(s + s, "two.stl");
  EXPECT_EQ(two.num_vertices(), 4);
  EXPECT_EQ(two.num_faces(), 4);
}
