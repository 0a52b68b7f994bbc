#include <gtest/gtest.h>

#include "io_test_util.h"
#include "polychrome/io/read_mesh.h"
#include "test_support.h"

using namespace polychrome;

using test::face;

TEST(ReadObj, VerticesFacesAndFanTriangulation) {
  Mesh m = read_mesh_from_memory(
      "# a quad and a triangle\n"
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\n"
      "f 1 2 3 4\n"
      "f 2 5 3\n",
      "quad.obj");
  ASSERT_EQ(m.num_vertices(), 5);
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{1, 4, 2}));
  // Fan from the first corner: (0 1 2) (0 2 3), then the triangle.
  ASSERT_EQ(m.num_triangles(), 3);
  EXPECT_EQ(m.triangles[0], (Tri{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (Tri{0, 2, 3}));
  EXPECT_EQ(m.triangles[2], (Tri{1, 4, 2}));
  EXPECT_EQ(m.triangle_face, (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(m.positions[2], Vec3(1, 1, 0));
  EXPECT_FALSE(m.colors.has_value());
}

TEST(ReadObj, SlashFormsNegativeIndicesCrlfAndIgnoredStatements) {
  const std::string text =
      "mtllib x.mtl\r\n"
      "o thing\r\n"
      "g group1\r\n"
      "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nv 0 0 1\r\n"
      "vt 0 0\r\nvt 1 0\r\nvt 0 1\r\n"
      "vn 0 0 1\r\n"
      "usemtl red\r\n"
      "s off\r\n"
      "f 1/1 2/2 3/3\r\n"
      "f 1//1 2//1 4//1\r\n"
      "f 1/1/1 3/3/1 4/1/1\r\n"
      "f -4 -2 -1   # relative: vertices 1 3 4\r\n"
      "l 1 2\r\n"
      "f -3/2/1 -2//1 -1/1\r\n";
  Mesh m = read_mesh_from_memory(text, "forms.obj");
  ASSERT_EQ(m.num_vertices(), 4);
  ASSERT_EQ(m.num_faces(), 5);
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{0, 1, 3}));
  EXPECT_EQ(face(m, 2), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(face(m, 3), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(face(m, 4), (std::vector<int>{1, 2, 3}));
}

TEST(ReadObj, RelativeIndicesCountFromVerticesReadSoFar) {
  // -1 means the last vertex defined *before* the face, not the last in the file.
  Mesh m = read_mesh_from_memory("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 5 5 5\nv 6 5 5\nf 3 -2 -1\n", "rel.obj");
  EXPECT_EQ(face(m, 0), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(face(m, 1), (std::vector<int>{2, 3, 4}));
}

TEST(ReadObj, VertexColorsWhenEveryVertexHasThem) {
  Mesh m = read_mesh_from_memory("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 0.5\nf 1 2 3\n", "c.obj");
  ASSERT_TRUE(m.colors.has_value());
  EXPECT_EQ((*m.colors)[0], Vec3(1, 0, 0));
  EXPECT_EQ((*m.colors)[2], Vec3(0, 0, 0.5));
  // One vertex without a color: no colors at all.
  Mesh n = read_mesh_from_memory("v 0 0 0 1 0 0\nv 1 0 0\nv 0 1 0 0 0 0.5\nf 1 2 3\n", "c.obj");
  EXPECT_FALSE(n.colors.has_value());
  // A weight (v x y z w) is not a color.
  Mesh w = read_mesh_from_memory("v 0 0 0 1\nv 1 0 0 1\nv 0 1 0 1\nf 1 2 3\n", "w.obj");
  EXPECT_FALSE(w.colors.has_value());
}

TEST(ReadObj, NumberFormsAndDegenerateFacesAndIsolatedVertices) {
  Mesh m = read_mesh_from_memory("v +1.5 -.25 1e-3\nv 1E2 0 0\nv 0 1 0\nv 9 9 9\nf 1 2 2\nf 1 2 3\n", "n.obj");
  EXPECT_EQ(m.positions[0], Vec3(1.5, -0.25, 1e-3));
  EXPECT_EQ(m.positions[1].x(), 100.0);
  EXPECT_EQ(m.num_faces(), 2);  // the degenerate face is kept
  EXPECT_EQ(m.num_vertices(), 4);  // vertex 4 is isolated and kept
}

TEST(ReadObj, ExtensionIsCaseInsensitive) {
  Mesh m = read_mesh_from_memory("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "dir.v2/UPPER.OBJ");
  EXPECT_EQ(m.num_faces(), 1);
}
